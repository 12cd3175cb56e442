"""The trot task's base config (paper Sec. III-D, the gait-switch partner): its rewards and commands, and the env
and -Play configs every robot folder (``omninet_gym.tasks.trot.config.<robot>``) subclasses."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from omninet_gym.config import CommandsCfg, DomainRandCfg, EnvCfg, ObservationsCfg, RewardTerm, TerminationsCfg, term
from omninet_gym.mdp import rewards as R
from omninet_gym.tasks.play import HELD, play_randomization, play_terminations


@dataclass
class TrotRewardsCfg:
    """Trot task (paper III-D): Table I without the jump and height terms, plus the gait terms a trot needs."""

    lin_vel_tracking: RewardTerm = term(R.lin_vel_tracking, 2.0)
    """Authors' walking value (config comment: "2 just for walking")."""
    ang_vel_tracking: RewardTerm = term(R.ang_vel_tracking, 2.0)
    """Twice the authors' walking value 1.0, at which the trot turns at a third of the commanded rate
    (docs/notes/training.md, "The trot partner")."""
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
    (0.33 of 0.4 m/s sideways still pays e^{-4 * 0.07^2} = 0.98), so without this term the trot stays short of the
    lateral command. With it the lateral speed passes the command and keeps rising with training
    (docs/notes/training.md, "The trot partner")."""


def trot_commands(resampling_time_s: float = 10.0) -> CommandsCfg:
    """Always "no jump" (paper III-D: the jump and height terms removed), lateral range past the 0.4 m/s the
    controller commands, so that command lies inside the trained range, away from its edge."""
    return CommandsCfg(stand_probability=1.0, min_speed=0.1, lin_vel_y=(-0.6, 0.6), resampling_time_s=resampling_time_s)


@dataclass
class TrotEnvCfg(EnvCfg):
    """The trot task: same commands and observations as the jump, gait rewards."""

    task: str = "trot"
    robot: str = ""
    """Set by each robot folder's subclass."""
    rewards: Any = field(default_factory=TrotRewardsCfg)
    commands: CommandsCfg = field(default_factory=trot_commands)
    randomization: DomainRandCfg = field(default_factory=lambda: DomainRandCfg(landing_start_fraction=0.3))
    """Table II plus landing starts: 30 % of episodes begin as a jump's landing, the states the trot policy takes
    over from in the trot <-> jump controller."""
    observations: ObservationsCfg = field(default_factory=lambda: ObservationsCfg(estimator_xy="window"))
    """The estimator's base x, y over the history window (heading frame): what the shipped trot policies estimate."""


@dataclass
class TrotPlayEnvCfg(TrotEnvCfg):
    """The trot task for ``play.py`` and evaluation: hour-long episodes, no randomisation, commands held."""

    terminations: TerminationsCfg = field(default_factory=play_terminations)
    randomization: DomainRandCfg = field(default_factory=play_randomization)
    commands: CommandsCfg = field(default_factory=lambda: trot_commands(HELD))


__all__ = ["TrotEnvCfg", "TrotPlayEnvCfg", "TrotRewardsCfg", "trot_commands"]
