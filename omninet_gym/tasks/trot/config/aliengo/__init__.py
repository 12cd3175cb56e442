"""The trot task on the Unitree Aliengo: its env configs and their registered ids (it trains from the ``trot`` learner
preset, no recipe)."""

from __future__ import annotations

from dataclasses import dataclass

from omninet_gym.registry import register_task
from omninet_gym.tasks.trot.trot_env_cfg import TrotEnvCfg, TrotPlayEnvCfg


@dataclass
class AliengoTrotEnvCfg(TrotEnvCfg):
    """``OmniTrot-Aliengo-v0``: the trot task on the Aliengo."""

    robot: str = "aliengo"


@dataclass
class AliengoTrotPlayEnvCfg(TrotPlayEnvCfg):
    """``OmniTrot-Aliengo-Play-v0``."""

    robot: str = "aliengo"


register_task("OmniTrot-Aliengo-v0", AliengoTrotEnvCfg)
register_task("OmniTrot-Aliengo-Play-v0", AliengoTrotPlayEnvCfg, play=True)

__all__ = ["AliengoTrotEnvCfg", "AliengoTrotPlayEnvCfg"]
