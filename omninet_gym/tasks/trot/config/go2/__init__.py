"""The trot task on the Unitree Go2: its env configs and their registered ids (it trains from the ``trot`` learner
preset, no recipe)."""

from __future__ import annotations

from dataclasses import dataclass

from omninet_gym.registry import register_task
from omninet_gym.tasks.trot.trot_env_cfg import TrotEnvCfg, TrotPlayEnvCfg


@dataclass
class Go2TrotEnvCfg(TrotEnvCfg):
    """``OmniTrot-Go2-v0``: the trot task on the Go2."""

    robot: str = "go2"


@dataclass
class Go2TrotPlayEnvCfg(TrotPlayEnvCfg):
    """``OmniTrot-Go2-Play-v0``."""

    robot: str = "go2"


register_task("OmniTrot-Go2-v0", Go2TrotEnvCfg)
register_task("OmniTrot-Go2-Play-v0", Go2TrotPlayEnvCfg, play=True)

__all__ = ["Go2TrotEnvCfg", "Go2TrotPlayEnvCfg"]
