"""Task presets: the paper's jump task (Table I), the authors' released weights, and the trot task.

``make_cfg(task, robot)`` is what ``gym.make`` uses; the registered ids are in ``omninet_gym/__init__.py``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from omninet_robots import get_robot

from . import rewards as R
from .config import EnvCfg, RewardTerm, term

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
    "authors": AuthorsJumpRewardsCfg,
    "flight_authors": FlightAuthorsJumpRewardsCfg,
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


COMMAND_STAGES: tuple[str, ...] = ("full", "in_place")
"""Command stages: ``full`` (the default ranges) or ``in_place`` (heights only: v = 0, yaw rate = 0; the first stage
of the authors' fallback curriculum, docs/sources.md §S11 #21). Wider ranges are a recipe stage's
(``omninet_gym.recipes``)."""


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
    "JumpRewardsCfg",
    "TrotRewardsCfg",
    "make_cfg",
    "make_eval_cfg",
    "with_commands",
    "with_terminations",
]
