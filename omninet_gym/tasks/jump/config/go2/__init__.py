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
    name="omni", task="jump", robot="go2", total=2750, env_options=JUMP_OPTIONS,
    stages=jump_stages(omni=500, progress=1000, quiet=1550, stepping=1800, tuck=1950, stand_poses=2150,
                       stand_starts=2300, steady=2550),
    why="the omnidirectional, height-commanded jump from nothing, on the default motors; the stage lengths cut to "
        "fit 4 h on 2 cores where the run from nothing's curves had flattened (in_place 600 -> 500, progress "
        "900 -> 550, quiet_stand 300 -> 250, stepping_stand 200 -> 150, stand_starts 300 -> 250)")
"""``python train.py --task jump --robot go2``: the default recipe."""

GO2_JUMP_ATHLETIC = Recipe(
    name="athletic", task="jump", robot="go2", total=3150, env_options=JUMP_OPTIONS,
    stages=(*GO2_JUMP.stages, *athletic_stages(far=2750, apex=2950)),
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
