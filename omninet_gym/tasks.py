"""Task presets: the paper's jump task (Table I), the authors' released weights, and the trot task.

``make_cfg(task, robot)`` is what ``gym.make`` uses; the registered ids are in ``omninet_gym/__init__.py``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from omninet_robots import get_robot

from . import rewards as R
from .config import CommandsCfg, CurriculumCfg, EnvCfg, RewardTerm, term

TASKS: tuple[str, ...] = ("jump", "trot")
"""Task names."""


@dataclass
class JumpRewardsCfg:
    """Paper Table I, term for term (weights before the dt = 0.02 scaling)."""

    height_tracking: RewardTerm = term(R.height_tracking, 1.0)
    """Task: e^{-20(z*-z)^2} (z = flight apex, docs/sources.md §S11 #2)."""
    successful_jump: RewardTerm = term(R.successful_jump, 20.0)
    """Task: n_jump, the +-0.04 m success rule (eq. 5)."""
    lin_vel_tracking: RewardTerm = term(R.lin_vel_tracking, 1.5)
    """Task: e^{-4||v*_xy - v_xy||^2}."""
    ang_vel_tracking: RewardTerm = term(R.ang_vel_tracking, 0.6)
    """Task: e^{-4(w*_yaw - w_yaw)^2}."""
    orientation: RewardTerm = term(R.orientation, -0.8)
    """Pose: ||g_xy||^2."""
    joint_angle_aerial: RewardTerm = term(R.joint_angle_aerial, -0.4)
    """Pose: sum |q - q^air| (flight, rising)."""
    joint_angle_prelanding: RewardTerm = term(R.joint_angle_prelanding, -0.6)
    """Pose: sum |q - q^pre| (flight, falling)."""
    joint_angle_landing: RewardTerm = term(R.joint_angle_landing, -0.12)
    """Pose: sum |q - q^ground| (on the ground)."""
    collisions: RewardTerm = term(R.collisions, -1.0)
    """Safety: hip/thigh/calf ground contacts."""
    joint_torque: RewardTerm = term(R.joint_torque, -1e-5)
    """Smoothness: ||tau||^2."""
    action_rate: RewardTerm = term(R.action_rate, -0.01)
    """Smoothness: ||a_t - a_{t-1}||^2."""
    joint_acc: RewardTerm = term(R.joint_acc, -2.5e-7)
    """Smoothness: ||qddot||^2."""


@dataclass
class AuthorsJumpRewardsCfg(JumpRewardsCfg):
    """The weights of the authors' released Go2 config (docs/sources.md §S4), for comparison runs."""

    height_tracking: RewardTerm = term(R.height_tracking, 2.0)
    successful_jump: RewardTerm = term(R.successful_jump, 40.0)
    lin_vel_tracking: RewardTerm = term(R.lin_vel_tracking, 1.0)
    ang_vel_tracking: RewardTerm = term(R.ang_vel_tracking, 0.5)
    orientation: RewardTerm = term(R.orientation, -0.4)
    joint_angle_aerial: RewardTerm = term(R.joint_angle_aerial, 0.0)
    """Not in the release."""
    joint_angle_prelanding: RewardTerm = term(R.joint_angle_prelanding, 0.0)
    """Not in the release."""
    joint_angle_landing: RewardTerm = term(R.joint_angle_landing, -0.02)
    """The six always-on *_motion terms: -0.02 per joint L1 to q^ (applied here on the ground)."""
    joint_torque: RewardTerm = term(R.joint_torque, -1e-6)
    action_rate: RewardTerm = term(R.action_rate, -0.001)
    feet_air_time: RewardTerm = term(R.feet_air_time, 1.0)
    """Authors' extra: pays feet air time > 0.5 s when a velocity is commanded."""
    stand_still: RewardTerm = term(R.stand_still, -0.1)
    """Authors' extra: joint L1 to q^ when no motion is commanded."""


@dataclass
class FlightJumpRewardsCfg(JumpRewardsCfg):
    """Table I with the height-tracking term paid only while airborne (option against the standing collapse)."""

    height_tracking: RewardTerm = term(R.height_tracking, 1.0, flight_only=True)
    """Task: e^{-20(z*-z)^2} on flight steps only: a stand earns nothing, every hop earns in proportion."""


@dataclass
class FlightLowPoseJumpRewardsCfg(FlightJumpRewardsCfg):
    """``paper_flight`` with the ground pose term at the authors' effective per-joint weight (option)."""

    joint_angle_landing: RewardTerm = term(R.joint_angle_landing, -0.02)
    """Pose: sum |q - q^ground| at -0.02, the authors' six *_motion terms (docs/sources.md §S4: 6 x 0.02 = Table I's
    0.12); at -0.12 on the 12-joint sum a 0.5 rad crouch of thighs and calves costs as much as the whole height
    reward."""


@dataclass
class FlightAuthorsPoseJumpRewardsCfg(FlightJumpRewardsCfg):
    """``paper_flight`` with the joint-angle terms as the authors' release had them (option): no aerial or
    pre-landing term, the ground term at -0.02 per joint. At Table I's -0.4 / -0.6 the two in-flight pose terms
    cost more per flight than the height term pays, so a policy that already hops learns to hop lower."""

    joint_angle_aerial: RewardTerm = term(R.joint_angle_aerial, 0.0)
    """Not in the release."""
    joint_angle_prelanding: RewardTerm = term(R.joint_angle_prelanding, 0.0)
    """Not in the release."""
    joint_angle_landing: RewardTerm = term(R.joint_angle_landing, -0.02)
    """The authors' six *_motion terms (6 x 0.02), applied on the ground."""


@dataclass
class FlightAuthorsJumpRewardsCfg(AuthorsJumpRewardsCfg):
    """The authors' released weights with the height term paid only in flight and without their two extras
    (option): ``stand_still`` also penalises the crouch of an in-place jump, ``feet_air_time`` pays walking."""

    height_tracking: RewardTerm = term(R.height_tracking, 2.0, flight_only=True)
    """Task: e^{-20(z*-z)^2} at the authors' weight 2.0, on flight steps only."""
    feet_air_time: RewardTerm = term(R.feet_air_time, 0.0)
    """Off."""
    stand_still: RewardTerm = term(R.stand_still, 0.0)
    """Off."""


@dataclass
class FlightAuthorsTrackJumpRewardsCfg(FlightAuthorsJumpRewardsCfg):
    """``flight_authors`` with the velocity and yaw-rate tracking weights tripled (option for the omnidirectional
    stage). With the authors' weights one successful jump (40 x dt) pays more than a whole jump cycle of perfect
    velocity tracking (1.0 x dt x ~30 steps), so a policy keeps jumping in place; at 3.0 / 1.5 tracking a cycle is
    worth about two successful jumps, close to Table I's balance (success 20, tracking 1.5 / 0.6)."""

    lin_vel_tracking: RewardTerm = term(R.lin_vel_tracking, 3.0)
    ang_vel_tracking: RewardTerm = term(R.ang_vel_tracking, 1.5)


@dataclass
class FlightAuthorsProgressJumpRewardsCfg(FlightAuthorsTrackJumpRewardsCfg):
    """``flight_authors_track`` plus linear progress terms (option for long and turning jumps). The exponential
    tracking kernels pay nothing once a command is far above what the policy reaches (v* = 2 m/s at 0.8 m/s:
    e^{-4 * 1.44} = 0.003; a 2.5 rad/s turn at 0.2 rad/s: 6e-10), so PPO sees no gradient towards longer or
    more turning jumps; the progress terms pay each m/s and rad/s gained in the commanded sense."""

    lin_vel_progress: RewardTerm = term(R.lin_vel_progress, 1.5)
    """Shaping: planar velocity along the command / commanded speed, in [0, 1]."""
    yaw_progress: RewardTerm = term(R.yaw_progress, 2.0)
    """Shaping: yaw rate in the commanded sense / commanded rate, in [0, 1]."""
    stand_quiet: RewardTerm = term(R.stand_quiet, -1.0)
    """Shaping: share of feet in the air + v_z^2 on stand commands (a quiet stand)."""


@dataclass
class FlightAuthorsProgressPoseJumpRewardsCfg(FlightAuthorsProgressJumpRewardsCfg):
    """``flight_authors_progress`` with the paper's two in-flight IK pose terms back, at small weights (option):
    the tucked aerial pose and the extended pre-landing pose of Table I at -0.15 / -0.1 instead of -0.4 / -0.6, at
    which they cost more per flight than the flight-only height term pays."""

    joint_angle_aerial: RewardTerm = term(R.joint_angle_aerial, -0.15)
    """Pose: sum |q - q^air| (flight, rising)."""
    joint_angle_prelanding: RewardTerm = term(R.joint_angle_prelanding, -0.1)
    """Pose: sum |q - q^pre| (flight, falling)."""


@dataclass
class FlightAuthorsProgressTuckJumpRewardsCfg(FlightAuthorsProgressJumpRewardsCfg):
    """``flight_authors_progress`` with the paper's aerial IK pose term alone, at -0.3 (option for the tuck): the
    legs fold towards the aerial foot targets while the robot rises. Without the pre-landing term, which at
    -0.1 pulled the legs back to the extended stance early in the descent (docs/training.md, "Pose terms")."""

    joint_angle_aerial: RewardTerm = term(R.joint_angle_aerial, -0.3)
    """Pose: sum |q - q^air| (flight, rising)."""
    joint_angle_prelanding: RewardTerm = term(R.joint_angle_prelanding, 0.0)
    """Off."""


@dataclass
class FlightAuthorsProgressSharpJumpRewardsCfg(FlightAuthorsProgressJumpRewardsCfg):
    """``flight_authors_progress`` with a sharper height kernel (option for apex precision): at the authors'
    coefficient 20 a jump 2 cm short of the command still earns 0.99 of the height term, so only the +-4 cm
    success bonus tells a near miss from a hit; at 100 it earns 0.96 at 2 cm and 0.85 at 4 cm."""

    height_tracking: RewardTerm = term(R.height_tracking, 2.0, coef=100.0, flight_only=True)
    """Task: e^{-100(z*-z)^2}, on flight steps only."""


@dataclass
class ShapedJumpRewardsCfg(FlightLowPoseJumpRewardsCfg):
    """``flight_lowpose`` plus an upward-velocity bonus (shaping option against the standing collapse)."""

    upward_velocity: RewardTerm = term(R.upward_velocity, 0.5)
    """Shaping: upward base speed, capped at the take-off speed the commanded apex needs."""


@dataclass
class TrotRewardsCfg:
    """Trot task (paper III-D): Table I without the jump and height terms, plus the gait terms a trot needs."""

    lin_vel_tracking: RewardTerm = term(R.lin_vel_tracking, 2.0)
    """Authors' walking value (config comment: "2 just for walking")."""
    ang_vel_tracking: RewardTerm = term(R.ang_vel_tracking, 2.0)
    """Twice the authors' walking value 1.0, at which a trot policy turned at a third of the commanded rate."""
    orientation: RewardTerm = term(R.orientation, -0.8)
    joint_angle_landing: RewardTerm = term(R.joint_angle_landing, -0.12)
    """Stay near the nominal pose while on the ground."""
    collisions: RewardTerm = term(R.collisions, -1.0)
    joint_torque: RewardTerm = term(R.joint_torque, -1e-5)
    action_rate: RewardTerm = term(R.action_rate, -0.01)
    joint_acc: RewardTerm = term(R.joint_acc, -2.5e-7)
    feet_air_time: RewardTerm = term(R.feet_air_time, 1.0, threshold=0.25)
    """Rewards swing phases longer than 0.25 s (a trot's swing; the authors' jump config used 0.5 s)."""
    base_height: RewardTerm = term(R.base_height, -10.0, target=0.32)
    """Hold the trot height (stand/trot command 0.32 m)."""
    lin_vel_z: RewardTerm = term(R.lin_vel_z, -2.0)
    """No bouncing."""
    stand_still: RewardTerm = term(R.stand_still, -0.1)
    lin_vel_progress: RewardTerm = term(R.lin_vel_progress, 1.0)
    """Planar velocity along the command / commanded speed, in [0, 1]: near the command the tracking kernel is flat
    (0.33 of 0.4 m/s sideways still pays e^{-4 * 0.07^2} = 0.98), and without this term the trot went sideways at
    0.8 of the commanded speed. Trained long with it the trot overshoots sideways (1.24-1.37 x after 300
    iterations; the shipped policy is 51 iterations in: docs/training.md, "The trot partner")."""


REWARD_PRESETS: dict[str, type] = {
    "paper": JumpRewardsCfg,
    "paper_flight": FlightJumpRewardsCfg,
    "flight_lowpose": FlightLowPoseJumpRewardsCfg,
    "flight_authors_pose": FlightAuthorsPoseJumpRewardsCfg,
    "flight_authors": FlightAuthorsJumpRewardsCfg,
    "flight_authors_track": FlightAuthorsTrackJumpRewardsCfg,
    "flight_authors_progress": FlightAuthorsProgressJumpRewardsCfg,
    "flight_authors_progress_pose": FlightAuthorsProgressPoseJumpRewardsCfg,
    "flight_authors_progress_tuck": FlightAuthorsProgressTuckJumpRewardsCfg,
    "flight_authors_progress_sharp": FlightAuthorsProgressSharpJumpRewardsCfg,
    "shaped": ShapedJumpRewardsCfg,
    "authors": AuthorsJumpRewardsCfg,
    "trot": TrotRewardsCfg,
}
"""Rewards configs by name."""


TERMINATION_SETS: dict[str, tuple[str, ...]] = {
    "paper": ("trunk", "hip", "thigh", "calf"),
    "authors": ("trunk", "hip", "thigh"),
}
"""Body groups whose ground contact ends an episode: the paper's list, or the authors' release (calf contacts
only penalised by the collision term; docs/sources.md §S6)."""


def with_terminations(cfg: EnvCfg, name: str) -> EnvCfg:
    """``cfg`` with the contact terminations of ``TERMINATION_SETS[name]``."""
    if name not in TERMINATION_SETS:
        raise ValueError(f"unknown terminations {name!r}; valid: {list(TERMINATION_SETS)}")
    return dataclasses.replace(cfg, terminations=dataclasses.replace(cfg.terminations,
                                                                     contact_bodies=TERMINATION_SETS[name]))


COMMAND_STAGES: tuple[str, ...] = ("full", "in_place", "omni")
"""Command stages: ``full`` (the default ranges), ``in_place`` (heights only: v = 0, yaw rate = 0; the first stage
of the authors' fallback curriculum, docs/sources.md §S11 #21) or ``omni`` (``OMNI_COMMANDS``: ranges wide enough
for the paper's long, side and turning jumps, widened by a curriculum from what an in-place jumper absorbs, with a
take-off assist annealed to zero; docs/training.md)."""

OMNI_COMMANDS = CommandsCfg(
    lin_vel_x=(-0.3, 2.0),  # ~1.1 m per jump at ~1.5 jumps/s needs ~1.7 m/s (paper Table III: 1.6 body lengths)
    lin_vel_y=(-0.8, 0.8),  # 0.3 m sideways per jump
    yaw_rate=(-3.5, 3.5),  # 90-180 deg per jump (paper Fig. 7: a 270 deg turning jump)
    zero_yaw_probability=0.5,  # straight jumps stay half of the draws
    zero_velocity_probability=0.3,  # in-place and pure turning jumps
)
"""Command ranges of the ``omni`` stage."""

STAND_START_PROBABILITY = 0.75
"""Share of episodes that begin with a stand start in the ``omni`` chain's optional stage 6 (``CommandsCfg``)."""

FALL_PENALTY = -200.0
"""Weight of the ``fall`` reward in the ``omni`` chain's optional stage 8: -4 per fall after the dt scaling, about
five successful jumps at the chain's weights (40 x 0.02 each)."""

TUCK_WEIGHT = 20.0
"""Weight of the ``flight_tuck`` reward in the ``omni`` chain's optional stage 9: a fully tucked successful jump
earns half of what its success does (``successful_jump`` 40 in ``flight_authors``)."""

STAND_POSE_FRACTION = 0.5
"""Share of resets that start at rest in the stand in the ``omni`` chain's optional stage 10."""

STEPS_PER_ITERATION = 24
"""Env steps per learning iteration of the training presets (``cpu``, ``omni``): the unit of the schedules."""


def omni_curriculum(robot: str = "go2") -> CurriculumCfg:
    """Schedules of the ``omni`` stage (``omninet_gym.curriculum``) on ``robot``: the reward stages begin at the
    iterations of its spec's ``omni_schedule``."""
    at = get_robot(robot).omni_schedule
    it = STEPS_PER_ITERATION
    return CurriculumCfg(
        command_scale_start=0.15,  # v_x 0.3 m/s, yaw 0.5 rad/s: what the in-place policy's landings absorb
        command_ramp_steps=500 * it,  # 500 iterations
        takeoff_assist=0.5,
        takeoff_assist_steps=800 * it,  # gone after 800 iterations
        reward_stages=tuple(stage for stage in (
            # stage 2: the tracking weights of flight_authors_track
            (at.tracking * it, {"lin_vel_tracking": 3.0, "ang_vel_tracking": 1.5}),
            # stage 3: + the linear progress terms and the quiet stand of flight_authors_progress
            (at.progress * it, {"lin_vel_progress": 1.5, "yaw_progress": 2.0, "stand_quiet": -1.0}),
            # stage 4: a quiet stand (at -1.0 the stand command still lifted the feet 28 % of the time)
            None if at.quiet_stand is None else (at.quiet_stand * it, {"stand_quiet": -4.0}),
            # stage 5: a stand that may step (at -4.0 heavy robots on slippery ground slid and fell standing)
            None if at.stepping_stand is None else (at.stepping_stand * it, {"stand_quiet": -2.0}),
            # stage 8 (option): a penalty on falls
            None if at.fall_penalty is None else (at.fall_penalty * it, {"fall": FALL_PENALTY}),
            None if at.fall_penalty_end is None else (at.fall_penalty_end * it, {"fall": 0.0}),
            # stage 9 (option): a tuck bonus per successful jump
            None if at.tuck is None else (at.tuck * it, {"flight_tuck": TUCK_WEIGHT}),
        ) if stage is not None),
        # stage 6 (option): stand starts (first jumps from a stand were 4-7 cm low; docs/training.md)
        stand_start_stages=tuple(stage for stage in (
            None if at.stand_starts is None else (at.stand_starts * it, STAND_START_PROBABILITY),
            # stage 7: stand starts off again
            None if at.stand_starts_end is None else (at.stand_starts_end * it, 0.0),
        ) if stage is not None),
        # stage 10 (option): starts at rest in the stand, the command the episode drew
        stand_pose_stages=() if at.stand_poses is None else ((at.stand_poses * it, STAND_POSE_FRACTION),),
    )


def make_cfg(task: str = "jump", robot: str = "go2", rewards: str | None = None, play: bool = False,
             commands: str = "full") -> EnvCfg:
    """The declared config of ``task`` on ``robot`` (``omninet_gym.variants``; ``play``: its -Play variant), with
    ``rewards`` (a ``REWARD_PRESETS`` name) and ``commands`` (a ``COMMAND_STAGES`` name) swapped in."""
    from .variants import variant_cfg

    cfg = variant_cfg(task, robot, play)
    if rewards is not None:
        if rewards not in REWARD_PRESETS:
            raise ValueError(f"unknown rewards preset {rewards!r}; valid: {list(REWARD_PRESETS)}")
        cfg.rewards = REWARD_PRESETS[rewards]()
    return with_commands(cfg, commands)


def with_commands(cfg: EnvCfg, stage: str) -> EnvCfg:
    """``cfg`` with the command stage ``stage`` of ``COMMAND_STAGES`` (``full`` leaves it as declared)."""
    if stage not in COMMAND_STAGES:
        raise ValueError(f"unknown command stage {stage!r}; valid: {list(COMMAND_STAGES)}")
    if stage == "in_place":
        c = cfg.commands
        c.lin_vel_x, c.lin_vel_y, c.yaw_rate = (0.0, 0.0), (0.0, 0.0), (0.0, 0.0)
    elif stage == "omni":
        resampling = cfg.commands.resampling_time_s
        cfg.commands = dataclasses.replace(OMNI_COMMANDS, resampling_time_s=resampling,
                                           stand_starts_at_rest_only=get_robot(cfg.robot).omni_schedule.stand_starts_at_rest)
        cfg.curriculum = omni_curriculum(cfg.robot)
    return cfg


WIDE_COMMAND_RANGES: dict[str, tuple[float, float]] = {
    "lin_vel_x": (-5.0, 5.0),
    "lin_vel_y": (-5.0, 5.0),
    "yaw_rate": (-20.0, 20.0),
    "height": (0.0, 2.0),
}
"""Command ranges of play/eval envs: wide, so the env never clips; leaving the *trained* ranges is warned about
as extrapolation (``omninet_rl.evaluate.CommandChecker``) instead."""


def make_eval_cfg(task: str, robot: str, terrain: str = "flat", randomize: bool = False, terminations: str = "paper",
                  motor: str | None = None, roughness: float | None = None) -> EnvCfg:
    """The evaluation / play preset: the play config (long episodes, no command resampling) with wide command
    ranges, and optionally the training randomisation; ``roughness`` [m] overrides the rough terrain's."""
    cfg = make_cfg(task, robot, play=True)
    cfg.motor = get_robot(robot).motor(motor)
    if randomize:  # the training randomisation, but every trial starts standing
        cfg.randomization = dataclasses.replace(make_cfg(task, robot).randomization, landing_start_fraction=0.0)
    c = cfg.commands
    c.lin_vel_x, c.lin_vel_y = WIDE_COMMAND_RANGES["lin_vel_x"], WIDE_COMMAND_RANGES["lin_vel_y"]
    c.yaw_rate, c.height = WIDE_COMMAND_RANGES["yaw_rate"], WIDE_COMMAND_RANGES["height"]
    c.height_levels = None
    cfg.terrain = dataclasses.replace(cfg.terrain, type=terrain)
    if roughness is not None:
        if terrain != "rough":
            raise ValueError(f"roughness applies to the rough terrain only, this is {terrain!r} (use terrain rough)")
        if roughness < 0:
            raise ValueError(f"roughness must be >= 0 m, got {roughness}")
        cfg.terrain.roughness = float(roughness)
    return with_terminations(cfg, terminations)


__all__ = [
    "COMMAND_STAGES",
    "REWARD_PRESETS",
    "TASKS",
    "TERMINATION_SETS",
    "WIDE_COMMAND_RANGES",
    "AuthorsJumpRewardsCfg",
    "FlightAuthorsJumpRewardsCfg",
    "FlightAuthorsPoseJumpRewardsCfg",
    "FlightAuthorsTrackJumpRewardsCfg",
    "FlightJumpRewardsCfg",
    "FlightLowPoseJumpRewardsCfg",
    "JumpRewardsCfg",
    "ShapedJumpRewardsCfg",
    "TrotRewardsCfg",
    "make_cfg",
    "make_eval_cfg",
    "with_commands",
    "with_terminations",
]
