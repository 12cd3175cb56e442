"""The jump task on the Unitree Go2: its env configs, its recipes and their registered ids."""

from __future__ import annotations

from dataclasses import dataclass

from omninet_gym.recipe import Recipe
from omninet_gym.registry import register_recipe, register_task
from omninet_gym.tasks.jump.jump_env_cfg import JumpEnvCfg, JumpPlayEnvCfg
from omninet_gym.tasks.jump.recipes import JUMP_OPTIONS, athletic_stages, jump_stages, paper_recipe


@dataclass
class Go2JumpEnvCfg(JumpEnvCfg):
    """``OmniJump-Go2-v0``: the paper's jump task on the Go2."""

    robot: str = "go2"


@dataclass
class Go2JumpPlayEnvCfg(JumpPlayEnvCfg):
    """``OmniJump-Go2-Play-v0``."""

    robot: str = "go2"


GO2_JUMP = Recipe(
    name="omni", task="jump", robot="go2", total=3350, env_options=JUMP_OPTIONS,
    stages=jump_stages(omni=600, progress=1100, quiet=2000, stepping=2300, tuck=2500, stand_poses=2700,
                       stand_starts=2850, steady=3150),
    why="the omnidirectional, height-commanded jump from nothing, on the default motors")
"""``python train.py --task jump --robot go2``: the default recipe."""

GO2_JUMP_ATHLETIC = Recipe(
    name="athletic", task="jump", robot="go2", total=3950, env_options=JUMP_OPTIONS,
    stages=(*GO2_JUMP.stages, *athletic_stages(far=3350, estimator=3550, height=3750)),
    why="the default recipe, then long and half-turn jumps past the paper's")
"""``--recipe athletic``: the default recipe's stages, then the stages past the paper (a run of the default recipe
continues into them with ``--resume <its checkpoint> --recipe athletic``)."""

register_recipe(GO2_JUMP, default=True)
register_recipe(GO2_JUMP_ATHLETIC)
register_recipe(paper_recipe("jump", "go2"))
register_task("OmniJump-Go2-v0", Go2JumpEnvCfg)
register_task("OmniJump-Go2-Play-v0", Go2JumpPlayEnvCfg, play=True)
register_task("OmniJump-Go2-Omni-v0", Go2JumpEnvCfg, recipe=GO2_JUMP)
register_task("OmniJump-Go2-Omni-Play-v0", Go2JumpPlayEnvCfg, play=True, recipe=GO2_JUMP)

__all__ = ["GO2_JUMP", "GO2_JUMP_ATHLETIC", "Go2JumpEnvCfg", "Go2JumpPlayEnvCfg"]
