"""The jump task's recipes (``omninet_gym.recipe``): the omnidirectional recipe's stages, parameterised by their start
iterations so each robot folder states its own timing, and the paper's configuration as a one-stage recipe.

Stage iterations are for the ``cpu`` learner preset (1024 envs x 24 steps per iteration); each stage's reason is
its ``why``, the measurements behind it are in docs/notes/training.md.
"""

from __future__ import annotations

from omninet_gym.recipe import CommandRamp, Recipe, Stage, TakeoffAssist

OMNI_COMMAND_RANGES: dict[str, object] = {
    "commands.lin_vel_x": (-0.3, 2.0),  # ~1.1 m per jump at ~1.5 jumps/s needs ~1.7 m/s (paper Table III)
    "commands.lin_vel_y": (-0.8, 0.8),  # 0.3 m sideways per jump
    "commands.yaw_rate": (-3.5, 3.5),  # 90-180 deg per jump (paper Fig. 7: a 270 deg turning jump)
    "commands.zero_yaw_probability": 0.5,  # straight jumps stay half of the draws
    "commands.zero_velocity_probability": 0.3,  # in-place and pure turning jumps
}
"""Command ranges of the omnidirectional stage."""

JUMP_OPTIONS = {"rewards": "flight_authors", "terminations": "authors", "estimator_xy": "window",
                "commands": "in_place"}
"""Starting env of the jump recipes: the authors' weights with the height term paid in flight (Table I's in-flight
pose terms make a hopping policy hop lower), their termination set (calf contacts penalised, not terminal: hard
landings touch a calf), the estimator's x, y over the history window (the spawn-relative target is unlearnable),
heights-only commands (the authors' first curriculum stage)."""


def jump_stages(omni: int, progress: int, quiet: int, stepping: int, tuck: int, stand_poses: int,
                 stand_starts: int, steady: int | None) -> tuple[Stage, ...]:
    """The omnidirectional jump recipe's stages at the given start iterations (per robot).

    Args:
        omni, progress, quiet, stepping, tuck, stand_poses, stand_starts, steady: each stage's first iteration;
            ``steady=None`` leaves the ``steady`` stage out (the recipe then ends with ``stand_starts``).

    Returns:
        The stages in order, from ``in_place`` at iteration 0.
    """
    stages = (
        Stage("in_place", 0, warm_start=True,
              why="clone a scripted state-feedback hopper (PPO from nothing settles into standing on a CPU budget), "
                  "then PPO on heights-only commands until the commanded apexes are hit"),
        Stage("omni", omni, env=OMNI_COMMAND_RANGES, command_ramp=CommandRamp(0.15, 500),
              takeoff_assist=TakeoffAssist(0.5, 800),
              rewards={"lin_vel_tracking": 3.0, "ang_vel_tracking": 1.5},
              why="wide v_x, v_y, yaw commands widened from what an in-place jumper absorbs, landings with the "
                  "commanded momentum assisted at first; tracking x3 (Table I's balance: at the authors' weights "
                  "one success outweighs a cycle of tracking, so the policy kept jumping in place)"),
        Stage("progress", progress, rewards={"lin_vel_progress": 1.5, "yaw_progress": 2.0, "stand_quiet": -1.0},
              algorithm={"entropy_coef": 0.0025},
              why="linear progress terms (the exponential kernels give no gradient far from the command: no "
                  "turning), a quiet stand on stand commands, a smaller entropy bonus (std had grown to 1.0)"),
        Stage("quiet_stand", quiet, rewards={"stand_quiet": -4.0, "stand_height": -100.0, "fall": -200.0},
              env={"terrain.type": "rough"},
              why="a quiet stand (at -1 the feet still lifted on 28 % of stand steps), on 4 cm bumps; a cost on the "
                  "stance height's error on stand commands (a still crouch is as quiet as the stance: one run of "
                  "three sank to a 0.20 m base from this stage on and kept it); a cost on falls (-4 per fall after "
                  "the dt scaling: 2-3 of 130 randomised spawns tip over in their first 0.8 s; paid only from "
                  "stand_starts on it removed two of them in one run of three, none in the other two)"),
        Stage("stepping_stand", stepping, rewards={"stand_quiet": -2.0},
              why="a stand that may step to catch itself (at -4 robots on slippery ground slid and fell standing)"),
        Stage("tuck", tuck, rewards={"flight_tuck": 20.0},
              why="a per-jump tuck bonus on the feet's body-frame height: Table I's aerial / pre-landing IK pose "
                  "terms did not make the legs tuck at any weight that kept the policy jumping"),
        Stage("stand_poses", stand_poses, env={"randomization.stand_pose_start_fraction": 0.5},
              why="half of the episodes start at rest in the stand, where every user's robot starts"),
        Stage("stand_starts", stand_starts,
              env={"commands.stand_start_probability": 0.75, "commands.stand_starts_at_rest_only": True,
                   "terminations.episode_length_s": 6.0},
              rewards={"jump_from_stand": 80.0, "jump_idle": -4.0},
              why="first jumps from a stand (they were 4-12 cm low), drawn only among starts at "
                  "rest so a stand command after a spawn keeps meaning a stand; a bonus paid by the first jump's "
                  "apex, and 6 s episodes for 3x the spawns and so the standing starts; a cost on each step of a "
                  "jump command that has gone 1 s without a jump (with the bonus alone a longer stage left the robot "
                  "standing through low commands; at -2 beside the fall cost the Aliengo still stood through 0.45 m "
                  "in 6 of 10 trials)"),
    )
    if steady is None:
        return stages
    return (
        *stages,
        Stage("steady", steady, algorithm={"policy_std_max": 0.15, "desired_kl": 0.05},
              env={"commands.stand_start_height": (0.45, 0.55), "commands.stand_start_in_place": 0.5},
              why="rollouts near the mean action the deployed policy acts with: the std bounded at 0.15 (at the "
                  "0.46 it had, the sampled policy always left the ground on a low in-place command from rest while "
                  "the mean stood through it in 16 of 30 trials, so the jump_idle cost was never paid), the KL target "
                  "raised so the mean moves as fast at the smaller std, and half of the stand starts ended by a "
                  "0.45-0.55 m jump in place, the command it stood through (either change alone left 10-21 of 30)"),
    )


ATHLETIC_COMMAND_RANGES: dict[str, object] = {
    "commands.lin_vel_x": (-0.3, 3.0),  # a 1.1 m cycle of ~0.55 s needs ~2 m/s; the paper's take-off: 3.08 m/s
    "commands.yaw_rate": (-10.0, 10.0),  # 270 deg in a ~0.55 s cycle needs ~8.6 rad/s; trained to 8 it turned ~210
}
"""Command ranges past the paper's jumps (long jumps, half-turn jumps)."""


def athletic_stages(far: int, apex: int) -> tuple[Stage, ...]:
    """Stages past the omnidirectional recipe's end (per robot): long and half-turn jumps with the base height from
    a network of its own, then every jump paid by its apex.

    Args:
        far, apex: each stage's first iteration.

    Returns:
        The two stages in order.
    """
    return (
        Stage("far", far, env=ATHLETIC_COMMAND_RANGES, takeoff_assist=TakeoffAssist(0.3, 200),
              algorithm={"estimator_height_network": True, "height_network_learning_rate": 3e-4},
              why="v_x to 3 m/s and yaw rates to 10 rad/s (at the omni stage's tops the jumps gave 0.9 m and "
                  "100-120 deg per cycle; trained to 6 rad/s they turned 190-196 deg per cycle, the command's "
                  "rate; trained to 8 rad/s the recipe's output turned 201-213 deg per cycle there, best 248, "
                  "and trained to 10 it turns 229-232 deg at 10 rad/s, best 275-280), landings with the commanded "
                  "momentum assisted at first; the base height from a network of its own (a copy of the "
                  "estimator) at its own fixed rate, read detached so that only L_reg trains it (departs from the "
                  "paper's Sec. II-B-3): through the hidden layers it shares with the other nine outputs the policy "
                  "gradient kept the flight RMSE at 1.9-3.6 cm, the whole estimate detached lost the first jumps "
                  "from a stand, the whole estimator at 3e-4 moved the policy's inputs faster than it could follow "
                  "(0.66 m vertical success 94 -> 80 %), and the height network in a stage after this one cost the "
                  "high vertical jumps (85 % at 0.66 m) where inside it they kept 91 %"),
        Stage("apex", apex, rewards={"jump_apex": 80.0}, algorithm={"height_network_learning_rate": 2e-3},
              why="every jump paid by its apex (1 - |apex - h*| / 0.10): eq. 5's +-0.04 m window and Table I's "
                  "flat e^{-20 (z* - z)^2} left the high apexes 1-2 cm low after far (mean 0.646 m at 0.66 m, "
                  "91 % success); at 80 the vertical success is >= 95 % on the command file after the 10 rad/s far "
                  "stage, the height network at 2e-3 keeps its flight RMSE at 0.6-2.3 cm (1e-3: 94 % at 0.66 m; "
                  "3e-3: a demo fall; 40 at 3e-4 after the 8 rad/s far: 2.1-2.3 cm on three commands)"),
    )


def paper_recipe(task: str, robot: str, total: int = 5000) -> Recipe:
    """The paper's configuration (Table I rewards, its commands and terminations) as one stage, for reference."""
    return Recipe(name="paper", task=task, robot=robot, total=total,
                  stages=(Stage("paper", 0, why="the paper's Table I configuration, unchanged"),),
                  why="the paper's configuration (on a CPU budget it settles into standing: docs/notes/training.md)")


__all__ = ["ATHLETIC_COMMAND_RANGES", "JUMP_OPTIONS", "OMNI_COMMAND_RANGES", "athletic_stages", "jump_stages",
           "paper_recipe"]
