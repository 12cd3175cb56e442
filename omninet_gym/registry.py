"""The registry of omninet's tasks and recipes: what each registered id builds, and the declared recipes.

The task folders (``omninet_gym.tasks.<task>.config.<robot>``) declare their env configs and recipes and call
:func:`register_task` / :func:`register_recipe` beside them; importing :mod:`omninet_gym` imports them all. This
module holds only the tables and their lookups (it imports no task), so every layer can read it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import gymnasium as gym
from omninet_robots import ROBOTS

from omninet_gym.config import EnvCfg
from omninet_gym.recipe import Recipe

ENTRY_POINT = "omninet_gym.factory:make_env"
"""What ``gym.make`` calls for every omninet id (with the entry's task, robot, play and recipe as keywords)."""
VECTOR_ENTRY_POINT = "omninet_gym.wrappers:make_vec_env"
"""What ``gym.make_vec`` calls (a numpy view of the batched env)."""


class TaskEntry(NamedTuple):
    """One registered id."""

    task: str
    """Task name (``jump``, ``trot``)."""
    robot: str
    """Robot name (``omninet_robots.ROBOTS``)."""
    play: bool
    """A -Play variant: hour-long episodes, no randomisation, commands held."""
    cfg_cls: type
    """The declared :class:`~omninet_gym.config.EnvCfg` subclass the id builds."""
    recipe: str | None
    """The recipe whose final env the id builds (the ``-Omni`` ids), or None for the declared config."""


TASK_IDS: dict[str, TaskEntry] = {}
"""Registered id -> its entry, filled by the task folders."""
RECIPES: dict[tuple[str, str, str], Recipe] = {}
"""(task, robot, recipe name) -> the declared recipe, filled by the task folders."""
DEFAULT_RECIPE: dict[tuple[str, str], str] = {}
"""(task, robot) -> the recipe ``train.py`` runs when none is named."""


def register_task(env_id: str, cfg_cls: type, *, play: bool = False, recipe: Recipe | None = None) -> None:
    """Register ``env_id`` with gymnasium and in :data:`TASK_IDS`.

    Args:
        env_id: The id, e.g. ``"OmniJump-Go2-v0"``.
        cfg_cls: Its declared config class; ``cfg_cls()`` is the env it builds (``task`` and ``robot`` are read
            from its defaults).
        play: Whether it is a -Play variant.
        recipe: Build the env ``recipe`` ends on instead (see ``omninet_gym.factory.recipe_env_cfg``).
    """
    if not (isinstance(cfg_cls, type) and issubclass(cfg_cls, EnvCfg)):
        raise TypeError(f"{env_id}: cfg_cls must be an EnvCfg subclass, got {cfg_cls!r}")
    probe: EnvCfg = cfg_cls()  # pyright: ignore[reportCallIssue]  (declared configs default every field)
    entry = TaskEntry(probe.task, probe.robot, play, cfg_cls, recipe.name if recipe is not None else None)
    if env_id in TASK_IDS and TASK_IDS[env_id] != entry:
        raise ValueError(f"{env_id} is already registered as {TASK_IDS[env_id]}")
    TASK_IDS[env_id] = entry
    if env_id in gym.registry:
        return
    kwargs: dict[str, Any] = {"task": entry.task, "robot": entry.robot, "play": play}
    if entry.recipe is not None:
        kwargs["recipe"] = entry.recipe
    gym.register(id=env_id, entry_point=ENTRY_POINT, vector_entry_point=VECTOR_ENTRY_POINT, kwargs=kwargs,
                 disable_env_checker=True, order_enforce=False)


def register_recipe(recipe: Recipe, default: bool = False) -> None:
    """Declare ``recipe`` for its task and robot (``default``: the one ``train.py`` runs when none is named)."""
    RECIPES[(recipe.task, recipe.robot, recipe.name)] = recipe
    if default:
        DEFAULT_RECIPE[(recipe.task, recipe.robot)] = recipe.name


def task_names() -> list[str]:
    """The registered task names."""
    return sorted({e.task for e in TASK_IDS.values()})


def task_id(task: str, robot: str, play: bool = False) -> str:
    """The registered id of ``task``'s declared config on ``robot``: ``task_id("jump", "go2") == "OmniJump-Go2-v0"``."""
    for env_id, e in TASK_IDS.items():
        if (e.task, e.robot, e.play) == (task, robot, play) and e.recipe is None:
            return env_id
    _raise_unknown(task, robot)
    raise ValueError(f"no registered id for task={task!r} robot={robot!r} play={play}")


def variant_cfg(task: str, robot: str, play: bool = False) -> EnvCfg:
    """A fresh declared config of ``task`` on ``robot`` (its -Play variant with ``play``)."""
    return TASK_IDS[task_id(task, robot, play)].cfg_cls()


def get_recipe(task: str, robot: str, name: str | None = None) -> Recipe:
    """The declared recipe ``name`` (None: the default) of ``task`` on ``robot``.

    Raises:
        ValueError: naming the valid recipes, when the task has none or ``name`` is unknown.
    """
    valid = sorted(n for t, r, n in RECIPES if (t, r) == (task, robot))
    if not valid:
        _raise_unknown(task, robot)
        raise ValueError(f"the {task} task has no recipes on {robot} (it trains from its preset); recipes: "
                         f"{sorted(RECIPES)}")
    name = name or DEFAULT_RECIPE.get((task, robot))
    if name is None or (task, robot, name) not in RECIPES:
        raise ValueError(f"no recipe {name!r} for {task} on {robot}; valid: {valid}")
    return RECIPES[(task, robot, name)]


def _raise_unknown(task: str, robot: str) -> None:
    if task not in task_names():
        raise ValueError(f"unknown task {task!r}; valid tasks: {task_names()}")
    if robot not in ROBOTS:
        raise ValueError(f"unknown robot {robot!r}; valid robots: {sorted(ROBOTS)}")


__all__ = ["DEFAULT_RECIPE", "RECIPES", "TASK_IDS", "TaskEntry", "get_recipe", "register_recipe", "register_task",
           "task_id", "task_names", "variant_cfg"]
