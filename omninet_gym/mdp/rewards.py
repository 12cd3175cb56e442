"""Reward terms (paper Table I and the trot task's extras) as free functions, and the manager that sums them.

Each term returns an unweighted (num_envs,) tensor; weights live in the task's rewards config
(``omninet_gym.tasks.presets``), so Table I reads 1:1 off ``JumpRewardsCfg``. The manager multiplies each weighted
term by the policy dt (legged_gym convention, docs/notes/sources.md §S1) and keeps per-episode sums.
"""

from __future__ import annotations

import dataclasses
import inspect
from typing import TYPE_CHECKING

import torch

from omninet_gym.config import RewardTerm, reward_terms
from omninet_gym.mdp.jump import FROM_STAND_S, Phase
from omninet_gym.utils.rotations import quat_rotate_inverse, yaw_quat

if TYPE_CHECKING:
    from omninet_gym.env import OmniJumpEnv


# -- task ---------------------------------------------------------------------------------------------
def height_tracking(env: OmniJumpEnv, coef: float = 20.0, signal: str = "apex",
                    flight_only: bool = False) -> torch.Tensor:
    """e^{-coef (z* - z)^2} for jump commands; z = the current flight's apex (``signal="apex"``, authors' code) or
    the instantaneous base height (``"instant"``, the paper's literal formula); ``flight_only`` pays only while
    airborne, so standing earns nothing from it."""
    z = env.jump.apex if signal == "apex" else env.state.base_height
    r = torch.exp(-coef * (env.commands.command[:, 3] - z) ** 2) * env.commands.is_jump
    if flight_only:
        r = r * (env.jump.in_flight & env.jump.mid_air)
    return r


def upward_velocity(env: OmniJumpEnv, gravity: float = 9.81) -> torch.Tensor:
    """Upward base speed for jump commands, capped at the take-off speed the commanded apex needs (shaping option,
    not in Table I): sqrt(2 g (h_cmd - h_nominal))."""
    h = env.commands.command[:, 3]
    cap = torch.sqrt(2 * gravity * (h - env.robot.nominal_height).clamp_min(0.0))
    vz = env.state.base_lin_vel_w[:, 2]
    return torch.minimum(vz.clamp_min(0.0), cap) * env.commands.is_jump


def successful_jump(env: OmniJumpEnv) -> torch.Tensor:
    """n_jump (eq. 5): 1 on the touch-down step of a jump whose apex is within +-0.04 m of the command."""
    return env.jump.success.float()


def lin_vel_tracking(env: OmniJumpEnv, coef: float = 4.0) -> torch.Tensor:
    """e^{-coef ||v*_xy - v_xy||^2} with v in the heading (yaw) frame."""
    v = quat_rotate_inverse(yaw_quat(env.state.yaw), env.state.base_lin_vel_w)[:, :2]
    return torch.exp(-coef * ((env.commands.command[:, :2] - v) ** 2).sum(dim=1))


def ang_vel_tracking(env: OmniJumpEnv, coef: float = 4.0) -> torch.Tensor:
    """e^{-coef (w*_yaw - w_yaw)^2} with the body-frame yaw rate."""
    return torch.exp(-coef * (env.commands.command[:, 2] - env.state.base_ang_vel_b[:, 2]) ** 2)


def lin_vel_progress(env: OmniJumpEnv, min_command: float = 0.1) -> torch.Tensor:
    """Planar velocity along the commanded direction as a fraction of the commanded speed, clipped to [0, 1]
    (shaping option, not in Table I). Unlike the exponential tracking kernel, whose gradient vanishes once the
    commanded speed is far above what the policy reaches (e^{-4 * 1.2^2} = 0.003), it pays every m/s gained."""
    v = quat_rotate_inverse(yaw_quat(env.state.yaw), env.state.base_lin_vel_w)[:, :2]
    cmd = env.commands.command[:, :2]
    speed_sq = (cmd * cmd).sum(dim=1)  # (v . v*/|v*|) / |v*| = v . v* / |v*|^2
    return ((v * cmd).sum(dim=1) / speed_sq.clamp_min(1e-12)).clamp(0.0, 1.0) * (speed_sq > min_command**2)


def yaw_progress(env: OmniJumpEnv, min_command: float = 0.1) -> torch.Tensor:
    """Body yaw rate in the commanded sense as a fraction of the commanded rate, clipped to [0, 1] (shaping option,
    not in Table I): the linear counterpart of ``ang_vel_tracking`` for turning jumps."""
    cmd = env.commands.command[:, 2]
    frac = env.state.base_ang_vel_b[:, 2] * cmd / (cmd * cmd).clamp_min(1e-12)  # w sign(w*) / |w*|
    return frac.clamp(0.0, 1.0) * (cmd.abs() > min_command)


# -- pose ---------------------------------------------------------------------------------------------
def orientation(env: OmniJumpEnv) -> torch.Tensor:
    """||g_xy||^2: tilt of the base (projected gravity off vertical)."""
    return (env.state.projected_gravity[:, :2] ** 2).sum(dim=1)


def _joint_target_l1(env: OmniJumpEnv, target: str, phases: tuple[Phase, ...]) -> torch.Tensor:
    err = (env.state.joint_pos - env.pose_targets[target]).abs().sum(dim=1)
    return err * env.jump.phase_mask(*phases)


def joint_angle_aerial(env: OmniJumpEnv) -> torch.Tensor:
    """sum_j |q_j - q^air_j| while airborne and rising (tucked legs from the IK of the aerial foot targets)."""
    return _joint_target_l1(env, "aerial", (Phase.FLIGHT_ASCENDING,))


def joint_angle_prelanding(env: OmniJumpEnv) -> torch.Tensor:
    """sum_j |q_j - q^pre_j| while airborne and falling (legs extended for touch-down)."""
    return _joint_target_l1(env, "prelanding", (Phase.FLIGHT_DESCENDING,))


def joint_angle_landing(env: OmniJumpEnv) -> torch.Tensor:
    """sum_j |q_j - q^ground_j| whenever a foot is on the ground (stance, take-off, landing)."""
    return _joint_target_l1(env, "landing", (Phase.STANCE, Phase.TAKEOFF, Phase.LANDING))


# -- safety and smoothness -----------------------------------------------------------------------------
def collisions(env: OmniJumpEnv, threshold: float = 0.1) -> torch.Tensor:
    """n_collision: hips, thighs and calves touching the ground (the trunk terminates instead)."""
    return (env.state.body_contact_force[:, 1:] > threshold).float().sum(dim=1)


def joint_torque(env: OmniJumpEnv) -> torch.Tensor:
    """||tau||^2 of the applied actuator torques."""
    return (env.state.joint_torque**2).sum(dim=1)


def action_rate(env: OmniJumpEnv) -> torch.Tensor:
    """||a_t - a_{t-1}||^2."""
    return ((env.action - env.last_action) ** 2).sum(dim=1)


def joint_acc(env: OmniJumpEnv) -> torch.Tensor:
    """||qddot||^2 by finite difference of joint velocities over one policy step."""
    return (((env.state.joint_vel - env.prev_joint_vel) / env.step_dt) ** 2).sum(dim=1)


# -- gait (trot task) ----------------------------------------------------------------------------------
def feet_air_time(env: OmniJumpEnv, threshold: float = 0.5) -> torch.Tensor:
    """sum_f (t_air,f - threshold) on each foot's first contact, only while a planar velocity is commanded."""
    at_contact = env.jump.feet_air_time_at_contact
    first_contact = at_contact > 0
    r = ((at_contact - threshold) * first_contact).sum(dim=1)
    return r * (env.commands.command[:, :2].norm(dim=1) > 0.1)


def stand_still(env: OmniJumpEnv) -> torch.Tensor:
    """sum_j |q_j - q^_j| when no motion is commanded."""
    idle = (env.commands.command[:, :3].abs().sum(dim=1) < 0.1).float()
    return (env.state.joint_pos - env.default_joint_pos).abs().sum(dim=1) * idle


def _stand_command(env: OmniJumpEnv, min_command: float) -> torch.Tensor:
    """(N,) bool: a stand command (no jump, no motion commanded)."""
    return ~env.commands.is_jump & (env.commands.command[:, :3].abs().sum(dim=1) < min_command)


def stand_quiet(env: OmniJumpEnv, min_command: float = 0.1) -> torch.Tensor:
    """Share of feet off the ground plus v_z^2, on stand commands only (no jump, no motion commanded): a jump
    policy's stand command is otherwise free to bob and step (shaping option, not in Table I)."""
    stand = _stand_command(env, min_command)
    lifted = 1.0 - env.jump.contact.float().mean(dim=1)
    return (lifted + env.state.base_lin_vel_w[:, 2] ** 2) * stand


def stand_height(env: OmniJumpEnv, min_command: float = 0.1) -> torch.Tensor:
    """(z - h*)^2 on stand commands only, h* the stand command's height (``CommandsCfg.stand_height``; shaping option,
    not in Table I). ``stand_quiet`` is as low in a still crouch as in the stance, and ``height_tracking`` is paid on
    jump commands only, so without this term nothing pays the stance height on a stand command."""
    stand = _stand_command(env, min_command)
    return (env.state.base_height - env.commands.command[:, 3]) ** 2 * stand


def flight_tuck(env: OmniJumpEnv, untucked: float = -0.30, tucked: float = -0.15) -> torch.Tensor:
    """On the touch-down of a successful jump: the share of the way from ``untucked`` to ``tucked`` [m] that the
    flight's highest mean foot height in the body frame reached, in [0, 1] (shaping option, not in Table I). Paid
    once per jump and only for a jump that met its height, so, unlike the per-step pose terms, skipping or
    lowering jumps does not pay; ``tucked`` is the tuck target of docs/notes/results.md (paper Table IV: -0.05 m)."""
    share = ((env.jump.tuck - untucked) / (tucked - untucked)).clamp(0.0, 1.0)
    return share * env.jump.success


def jump_from_stand(env: OmniJumpEnv, min_stance: float = FROM_STAND_S, scale: float = 0.10) -> torch.Tensor:
    """On the touch-down of a jump command's jump (``JumpTracker.jumped``) taken at least ``min_stance`` [s] after
    the last jump landed: 1 - |apex - h*| / ``scale``, clipped to [0, 1] (shaping option, not in Table I). The first
    jump from a stand, which every user's robot starts with, is rare in training (a hop's stance is ~0.1-0.25 s)
    and comes short; a success-only bonus is never paid while it misses, this one pays every centimetre towards
    the command. A shuffle of the feet (a flight that does not rise) is neither paid nor restarts the stance. At
    the recipe's weight a pause between hops does not pay; at 2.5 times it the policy paused to be paid again, and
    paying only a command's first jump left some robots standing on jump commands
    (docs/notes/training.md, "What the first-jump bonus was paid on")."""
    return jump_apex(env, scale) * (env.jump.stance_time >= min_stance)


def jump_apex(env: OmniJumpEnv, scale: float = 0.10) -> torch.Tensor:
    """On the touch-down of every jump command's jump (``JumpTracker.jumped``): 1 - |apex - h*| / ``scale``, clipped
    to [0, 1], else 0 (shaping option, not in Table I). Eq. 5's +-0.04 m window pays a jump 3.9 cm low as much as an
    exact one, and Table I's e^{-20 (z* - z)^2} is flat there (0.97 at 4 cm), so nothing pulls a policy whose apexes
    sit 1-3 cm low onto the command; this term pays every centimetre. Shape: (num_envs,)."""
    j = env.jump
    landed = j.touchdown & j.jumped & env.commands.is_jump
    return (1.0 - (j.apex - env.commands.command[:, 3]).abs() / scale).clamp(0.0, 1.0) * landed


def jump_idle(env: OmniJumpEnv, after: float = 1.0) -> torch.Tensor:
    """1 on each step of a jump command that has gone ``after`` [s] without a jump (``JumpTracker.wait_time``), else
    0 (shaping option, not in Table I; use a negative weight). Eq. 5 pays successes only, so standing on a jump
    command costs nothing but the successes missed; once the first jump from a stand is paid extra
    (``jump_from_stand``), standing through low commands becomes the cheaper answer. A hop's cycle and a first jump's
    wait stay well below 1 s."""
    return (env.jump.wait_time > after).float()


def fall(env: OmniJumpEnv) -> torch.Tensor:
    """1 on the step a termination ends the episode (a fall; time-outs and leaving the terrain do not count): the
    termination penalty of Isaac Lab and legged_gym (shaping option, not in Table I). Rewards are computed after the
    terminations of the same step (``OmniJumpEnv.step``)."""
    terminated = env.termination_manager.terminated
    if terminated is None:
        raise RuntimeError("the fall reward needs the terminations of this step; compute them first")
    return terminated.float()


def base_height(env: OmniJumpEnv, target: float = 0.32) -> torch.Tensor:
    """(z - target)^2: keep the trot's base height."""
    return (env.state.base_height - target) ** 2


def lin_vel_z(env: OmniJumpEnv) -> torch.Tensor:
    """v_z^2 in the body frame: no bouncing while trotting."""
    return env.state.base_lin_vel_b[:, 2] ** 2


# -- manager ------------------------------------------------------------------------------------------
class RewardManager:
    """Evaluates the weighted terms of a rewards config and keeps per-episode sums per term."""

    def __init__(self, rewards_cfg: object, num_envs: int, step_dt: float, device: torch.device,
                 weights: dict[str, float] | None = None):
        # copies, so the config is never touched; ``weights`` (a recipe stage's, ``EnvCfg.reward_weights``) override
        # the config's and may add a term it does not declare, with its function's default parameters
        weights = dict(weights or {})
        self.terms: dict[str, RewardTerm] = {k: dataclasses.replace(t) for k, t in reward_terms(rewards_cfg).items()}
        for name in sorted(set(weights) - set(self.terms)):
            func = globals().get(name)
            if not inspect.isfunction(func) or func.__module__ != __name__ or name.startswith("_"):
                raise ValueError(f"reward weight {name!r} names neither a term of these rewards nor a reward function "
                                 "of omninet_gym.mdp.rewards")
            self.terms[name] = RewardTerm(func, 0.0)
        for name, w in weights.items():
            self.terms[name].weight = float(w)
        self.terms = {k: t for k, t in self.terms.items() if t.weight != 0.0}
        self.step_dt = step_dt
        self.episode_sums = {k: torch.zeros(num_envs, device=device) for k in self.terms}
        self._bad_per_term = {k: torch.zeros((), dtype=torch.long, device=device) for k in self.terms}
        self.last_non_finite = torch.zeros((), dtype=torch.long, device=device)
        """Non-finite term values of the last :meth:`compute` (each counted as 0 in the reward)."""
        self.last_terms: dict[str, torch.Tensor] = {}

    def compute(self, env: OmniJumpEnv) -> torch.Tensor:
        """Total reward (N,), sum of weight * term * dt. A non-finite term value counts as 0 and is counted:
        :attr:`non_finite` (per term, since construction) and :attr:`last_non_finite` (this step's total)."""
        total = torch.zeros(env.num_envs, device=env.device)
        bad = torch.zeros((), dtype=torch.long, device=env.device)
        for name, t in self.terms.items():
            raw = t.func(env, **t.params)
            finite = torch.isfinite(raw)
            n_bad = (~finite).sum()
            self._bad_per_term[name] += n_bad
            bad = bad + n_bad
            value = torch.where(finite, raw, torch.zeros_like(raw))
            value = value * (t.weight * self.step_dt)
            self.last_terms[name] = value
            self.episode_sums[name] += value
            total += value
        self.last_non_finite = bad
        return total

    @property
    def non_finite(self) -> dict[str, int]:
        """Non-finite values per term since construction (terms with none left out)."""
        return {k: int(v) for k, v in self._bad_per_term.items() if int(v)}

    def episode_log(self, env_ids: torch.Tensor, episode_length_s: float) -> dict[str, float]:
        """Mean episode sum per term over ``env_ids`` divided by the episode length (Isaac Lab style); resets
        those sums."""
        out = {}
        for name, s in self.episode_sums.items():
            out[f"Episode_Reward/{name}"] = float(s[env_ids].mean()) / episode_length_s
            s[env_ids] = 0.0
        return out
