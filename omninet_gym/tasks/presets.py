"""Named parts a config can be built from: reward presets, termination sets, command stages, and the evaluation
env (``make_eval_cfg``). ``make_cfg(task, robot)`` is the declared config of a registered id with parts swapped in.
"""

from __future__ import annotations

import dataclasses

from omninet_robots import get_robot

from omninet_gym.config import EnvCfg
from omninet_gym.registry import variant_cfg
from omninet_gym.tasks.jump.jump_env_cfg import AuthorsJumpRewardsCfg, FlightAuthorsJumpRewardsCfg, JumpRewardsCfg
from omninet_gym.tasks.trot.trot_env_cfg import TrotRewardsCfg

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
only penalised by the collision term; docs/notes/sources.md §S6)."""


def with_terminations(cfg: EnvCfg, name: str) -> EnvCfg:
    """``cfg`` with the contact terminations of ``TERMINATION_SETS[name]``."""
    if name not in TERMINATION_SETS:
        raise ValueError(f"unknown terminations {name!r}; valid: {list(TERMINATION_SETS)}")
    return dataclasses.replace(cfg, terminations=dataclasses.replace(cfg.terminations,
                                                                     contact_bodies=TERMINATION_SETS[name]))


COMMAND_STAGES: tuple[str, ...] = ("full", "in_place")
"""Command stages: ``full`` (the default ranges) or ``in_place`` (heights only: v = 0, yaw rate = 0; the first stage
of the authors' fallback curriculum, docs/notes/sources.md §S11 #21). Wider ranges are a recipe stage's
(``omninet_gym.tasks.<task>.config.<robot>``)."""


def make_cfg(task: str = "jump", robot: str = "go2", rewards: str | None = None, play: bool = False,
             commands: str = "full") -> EnvCfg:
    """The declared config of ``task`` on ``robot`` (``play``: its -Play variant), with ``rewards`` (a
    ``REWARD_PRESETS`` name) and ``commands`` (a ``COMMAND_STAGES`` name) swapped in."""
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
    "TERMINATION_SETS",
    "WIDE_COMMAND_RANGES",
    "make_cfg",
    "make_eval_cfg",
    "with_commands",
    "with_terminations",
]
