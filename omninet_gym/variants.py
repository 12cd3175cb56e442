"""One declared config per registered task variant (task x robot x training/play), as mjlab declares its tasks.

Each class is a complete :class:`~omninet_gym.config.EnvCfg`: ``OmniJump-Go2-v0`` *is* ``Go2JumpEnvCfg()``.
``gym.make(id, ...)`` builds the declared config and applies the keyword overrides (``omninet_gym.registry``);
``train.py`` flags are the same overrides. Per-robot numbers live in the robot spec (``omninet_robots``), per-task
numbers in the rewards / commands configs of ``omninet_gym.tasks``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from .config import CommandsCfg, DomainRandCfg, EnvCfg, TerminationsCfg
from .tasks import JumpRewardsCfg, TrotRewardsCfg

HELD = 1e9
"""Command resampling period [s] of the -Play variants: commands stay as set."""


def _trot_commands(resampling_time_s: float = 10.0) -> CommandsCfg:
    # the trot partner is always commanded "no jump" (paper III-D: the jump and height terms removed)
    # lateral range past the 0.4 m/s the controller commands (the default +-0.5 left it near the edge)
    return CommandsCfg(stand_probability=1.0, min_speed=0.1, lin_vel_y=(-0.6, 0.6), resampling_time_s=resampling_time_s)


def _play_terminations() -> TerminationsCfg:
    return TerminationsCfg(episode_length_s=3600.0)


def _play_randomization() -> DomainRandCfg:
    """No Table II randomisation and no initial-state noise: every robot of a -Play env is the same."""
    return DomainRandCfg(payload=False, friction=False, com_shift=False, motor_strength=False, actuation_delay=False,
                         joint_friction=False, push=False, init_joint_scale=(1.0, 1.0), init_base_velocity=0.0)


@dataclass
class Go2JumpEnvCfg(EnvCfg):
    """``OmniJump-Go2-v0``: the paper's jump task (Table I rewards, Table II randomisation) on the Go2."""

    task: str = "jump"
    robot: str = "go2"
    rewards: Any = field(default_factory=JumpRewardsCfg)


@dataclass
class AliengoJumpEnvCfg(Go2JumpEnvCfg):
    """``OmniJump-Aliengo-v0``: the same task on the Aliengo."""

    robot: str = "aliengo"


@dataclass
class Go2TrotEnvCfg(EnvCfg):
    """``OmniTrot-Go2-v0``: the trot task (paper III-D): same commands and observations, gait rewards."""

    task: str = "trot"
    robot: str = "go2"
    rewards: Any = field(default_factory=TrotRewardsCfg)
    commands: CommandsCfg = field(default_factory=_trot_commands)
    randomization: DomainRandCfg = field(default_factory=lambda: DomainRandCfg(landing_start_fraction=0.3))
    """Table II plus landing starts: 30 % of episodes begin as a jump's landing, the states the trot policy takes
    over from in the trot <-> jump controller."""


@dataclass
class AliengoTrotEnvCfg(Go2TrotEnvCfg):
    """``OmniTrot-Aliengo-v0``."""

    robot: str = "aliengo"


class _Play:
    """Marker of the -Play variants (``play.py``, evaluation): hour-long episodes, no randomisation, commands held."""


@dataclass
class Go2JumpPlayEnvCfg(Go2JumpEnvCfg, _Play):
    """``OmniJump-Go2-Play-v0``."""

    terminations: TerminationsCfg = field(default_factory=_play_terminations)
    randomization: DomainRandCfg = field(default_factory=_play_randomization)
    commands: CommandsCfg = field(default_factory=lambda: CommandsCfg(resampling_time_s=HELD))


@dataclass
class AliengoJumpPlayEnvCfg(Go2JumpPlayEnvCfg):
    """``OmniJump-Aliengo-Play-v0``."""

    robot: str = "aliengo"


@dataclass
class Go2TrotPlayEnvCfg(Go2TrotEnvCfg, _Play):
    """``OmniTrot-Go2-Play-v0``."""

    terminations: TerminationsCfg = field(default_factory=_play_terminations)
    randomization: DomainRandCfg = field(default_factory=_play_randomization)
    commands: CommandsCfg = field(default_factory=lambda: _trot_commands(HELD))


@dataclass
class AliengoTrotPlayEnvCfg(Go2TrotPlayEnvCfg):
    """``OmniTrot-Aliengo-Play-v0``."""

    robot: str = "aliengo"


VARIANTS: dict[str, type] = {
    "OmniJump-Go2-v0": Go2JumpEnvCfg,
    "OmniJump-Aliengo-v0": AliengoJumpEnvCfg,
    "OmniTrot-Go2-v0": Go2TrotEnvCfg,
    "OmniTrot-Aliengo-v0": AliengoTrotEnvCfg,
    "OmniJump-Go2-Play-v0": Go2JumpPlayEnvCfg,
    "OmniJump-Aliengo-Play-v0": AliengoJumpPlayEnvCfg,
    "OmniTrot-Go2-Play-v0": Go2TrotPlayEnvCfg,
    "OmniTrot-Aliengo-Play-v0": AliengoTrotPlayEnvCfg,
}
"""Registered id -> its declared config class."""


def variant_cfg(task: str, robot: str, play: bool = False) -> EnvCfg:
    """A fresh declared config of ``task`` on ``robot`` (the -Play variant with ``play``)."""
    for cls in VARIANTS.values():
        probe = cls.__dataclass_fields__
        if probe["task"].default == task and probe["robot"].default == robot and issubclass(cls, _Play) == play:
            return cls()
    tasks = sorted({c.__dataclass_fields__["task"].default for c in VARIANTS.values()})
    robots = sorted({c.__dataclass_fields__["robot"].default for c in VARIANTS.values()})
    if task not in tasks:
        raise ValueError(f"unknown task {task!r}; valid tasks: {tasks}")
    raise ValueError(f"unknown robot {robot!r}; valid robots: {robots}")


__all__ = [
    "VARIANTS",
    "AliengoJumpEnvCfg",
    "AliengoJumpPlayEnvCfg",
    "AliengoTrotEnvCfg",
    "AliengoTrotPlayEnvCfg",
    "Go2JumpEnvCfg",
    "Go2JumpPlayEnvCfg",
    "Go2TrotEnvCfg",
    "Go2TrotPlayEnvCfg",
    "variant_cfg",
]
