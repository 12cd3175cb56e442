"""The jump task's base config (paper Sec. III-A, Table I): its reward weights, and the env and -Play configs every
robot folder (``omninet_gym.tasks.jump.config.<robot>``) subclasses."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omninet_gym.config import CommandsCfg, DomainRandCfg, EnvCfg, RewardTerm, TerminationsCfg, term
from omninet_gym.mdp import rewards as R
from omninet_gym.tasks.play import HELD, play_randomization, play_terminations


@dataclass
class JumpRewardsCfg:
    """Paper Table I, term for term (weights before the dt = 0.02 scaling)."""

    height_tracking: RewardTerm = term(R.height_tracking, 1.0)
    """Task: e^{-20(z*-z)^2} (z = flight apex, docs/notes/sources.md §S11 #2)."""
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
    """The weights of the authors' released Go2 config (docs/notes/sources.md §S4), for comparison runs."""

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
class JumpEnvCfg(EnvCfg):
    """The paper's jump task: Table I rewards, Table II randomisation, the paper's command ranges."""

    task: str = "jump"
    robot: str = ""
    """Set by each robot folder's subclass."""
    rewards: Any = field(default_factory=JumpRewardsCfg)


@dataclass
class JumpPlayEnvCfg(JumpEnvCfg):
    """The jump task for ``play.py`` and evaluation: hour-long episodes, no randomisation, commands held."""

    terminations: TerminationsCfg = field(default_factory=play_terminations)
    randomization: DomainRandCfg = field(default_factory=play_randomization)
    commands: CommandsCfg = field(default_factory=lambda: CommandsCfg(resampling_time_s=HELD))


__all__ = ["AuthorsJumpRewardsCfg", "FlightAuthorsJumpRewardsCfg", "JumpEnvCfg", "JumpPlayEnvCfg", "JumpRewardsCfg"]
