"""The jump task on the Unitree Aliengo: its env configs, its recipes and their registered ids."""

from __future__ import annotations

from dataclasses import dataclass

from omninet_gym.recipe import Recipe
from omninet_gym.registry import register_recipe, register_task
from omninet_gym.tasks.jump.jump_env_cfg import JumpEnvCfg, JumpPlayEnvCfg
from omninet_gym.tasks.jump.recipes import JUMP_OPTIONS, jump_stages, paper_recipe


@dataclass
class AliengoJumpEnvCfg(JumpEnvCfg):
    """``OmniJump-Aliengo-v0``: the paper's jump task on the Aliengo."""

    robot: str = "aliengo"


@dataclass
class AliengoJumpPlayEnvCfg(JumpPlayEnvCfg):
    """``OmniJump-Aliengo-Play-v0``."""

    robot: str = "aliengo"


ALIENGO_JUMP = Recipe(
    name="omni", task="jump", robot="aliengo", total=3150, env_options=JUMP_OPTIONS,
    stages=jump_stages(omni=600, progress=1100, quiet=2000, stepping=2300, tuck=2500, stand_poses=2700,
                       stand_starts=2850, steady=None),
    why="the omnidirectional, height-commanded jump from nothing, on the default motors; without the Go2's steady "
        "stage (on the Aliengo it made 10 of 30 stands bounce at 1.6-3.5 cm std and the first 0.66 m jump from a "
        "stand succeed in 5 of 10, against 1 of 30 and 10 of 10 at its start)")
"""``python train.py --task jump --robot aliengo``: the default recipe (the Go2's stage timing, without ``steady``)."""

register_recipe(ALIENGO_JUMP, default=True)
register_recipe(paper_recipe("jump", "aliengo"))
register_task("OmniJump-Aliengo-v0", AliengoJumpEnvCfg)
register_task("OmniJump-Aliengo-Play-v0", AliengoJumpPlayEnvCfg, play=True)
register_task("OmniJump-Aliengo-Omni-v0", AliengoJumpEnvCfg, recipe=ALIENGO_JUMP)
register_task("OmniJump-Aliengo-Omni-Play-v0", AliengoJumpPlayEnvCfg, play=True, recipe=ALIENGO_JUMP)

__all__ = ["ALIENGO_JUMP", "AliengoJumpEnvCfg", "AliengoJumpPlayEnvCfg"]
