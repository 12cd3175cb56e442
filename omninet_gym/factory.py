"""Building envs: the factory ``gym.make`` calls for every omninet id, and the configs it starts from.

``make_env(task, robot, ...)`` is also the Python entry point: keyword overrides swap named parts
(``omninet_gym.tasks.presets``) into the declared config of the registered id (``omninet_gym.registry``).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from omninet_robots import get_robot

from omninet_gym.config import CurriculumCfg, EnvCfg
from omninet_gym.env import OmniJumpEnv
from omninet_gym.recipe import env_cfg_at
from omninet_gym.registry import get_recipe, variant_cfg
from omninet_gym.tasks.presets import make_cfg, with_terminations

_MAKE_KWARGS = ("num_envs", "device", "seed", "cfg", "backend", "terrain", "rewards", "estimator_xy", "terminations",
                "commands", "motor", "render_mode", "recipe")


def make_env_cfg(
    task: str,
    robot: str,
    play: bool = False,
    backend: str | None = None,
    terrain: str | None = None,
    rewards: str | None = None,
    estimator_xy: str | None = None,
    terminations: str | None = None,
    commands: str | None = None,
    motor: str | None = None,
) -> EnvCfg:
    """The declared config of ``task`` on ``robot`` with the named parts swapped in: ``rewards`` (a
    ``omninet_gym.tasks.presets.REWARD_PRESETS`` name), ``commands`` (a ``COMMAND_STAGES`` name), ``terminations`` (a
    key of ``TERMINATION_SETS``), ``estimator_xy``, ``terrain``, ``backend`` and ``motor``
    (``omninet_robots.MOTORS``)."""
    cfg = make_cfg(task, robot, rewards=rewards, play=play, commands=commands or "full")
    return override_cfg(cfg, backend=backend, terrain=terrain, estimator_xy=estimator_xy, terminations=terminations,
                        motor=motor)


def recipe_env_cfg(task: str, robot: str, recipe: str | None = None, play: bool = False) -> EnvCfg:
    """The env ``recipe`` (None: the task's default) trains its policy on at its last iteration, its ramps done
    (commands at full scale, no take-off assist); ``play``: with the -Play variant's episodes, randomisation and
    held commands (no stand starts)."""
    r = get_recipe(task, robot, recipe)
    cfg = env_cfg_at(r, make_env_cfg(task, robot, **r.env_options), r.total - 1, 1)
    cfg = dataclasses.replace(cfg, curriculum=CurriculumCfg())
    if play:
        p = variant_cfg(task, robot, play=True)
        cfg = dataclasses.replace(
            cfg, randomization=p.randomization,
            terminations=dataclasses.replace(cfg.terminations, episode_length_s=p.terminations.episode_length_s),
            commands=dataclasses.replace(cfg.commands, resampling_time_s=p.commands.resampling_time_s,
                                         stand_start_probability=0.0))
    return cfg


def override_cfg(cfg: EnvCfg, backend: str | None = None, terrain: str | None = None, estimator_xy: str | None = None,
                 terminations: str | None = None, motor: str | None = None) -> EnvCfg:
    """``cfg`` with the parts given (None: kept) replaced; see :func:`make_env_cfg`."""
    if backend is not None:
        cfg = dataclasses.replace(cfg, backend=backend)
    if motor is not None:
        cfg = dataclasses.replace(cfg, motor=get_robot(cfg.robot).motor(motor))
    if terrain is not None:
        cfg = dataclasses.replace(cfg, terrain=dataclasses.replace(cfg.terrain, type=terrain))
    if estimator_xy is not None:
        cfg = dataclasses.replace(cfg, observations=dataclasses.replace(cfg.observations, estimator_xy=estimator_xy))
    if terminations is not None:
        cfg = with_terminations(cfg, terminations)
    return cfg


def make_env(
    task: str,
    robot: str,
    play: bool = False,
    num_envs: int = 1,
    device: str = "cpu",
    seed: int | None = 0,
    cfg: EnvCfg | None = None,
    backend: str | None = None,
    terrain: str | None = None,
    rewards: str | None = None,
    estimator_xy: str | None = None,
    terminations: str | None = None,
    commands: str | None = None,
    motor: str | None = None,
    render_mode: str | None = None,
    recipe: str | None = None,
    **unknown: Any,
) -> OmniJumpEnv:
    """Build an env: ``cfg`` overrides the preset entirely; ``backend``, ``terrain``, ``rewards``,
    ``estimator_xy``, ``terminations`` (a key of ``TERMINATION_SETS``) and ``commands`` (a command stage of
    ``COMMAND_STAGES``) and ``motor`` (``omninet_robots.MOTORS``) override parts; ``recipe`` starts from the
    env that recipe ends on (:func:`recipe_env_cfg`, the ``-Omni`` ids)."""
    if unknown:
        raise TypeError(f"unknown arguments {sorted(unknown)}; valid: {list(_MAKE_KWARGS)}")
    if cfg is None and recipe is not None:
        if rewards is not None or commands is not None:
            raise ValueError("pass either recipe or rewards/commands, not both")
        cfg = recipe_env_cfg(task, robot, recipe, play)
    elif cfg is None:
        cfg = make_env_cfg(task, robot, play=play, rewards=rewards, commands=commands)
    elif rewards is not None or commands is not None:
        raise ValueError("pass either cfg or rewards/commands, not both")
    cfg = override_cfg(cfg, backend=backend, terrain=terrain, estimator_xy=estimator_xy, terminations=terminations,
                       motor=motor)
    return OmniJumpEnv(cfg, num_envs=num_envs, device=device, seed=seed, render_mode=render_mode)


__all__ = ["make_env", "make_env_cfg", "override_cfg", "recipe_env_cfg"]
