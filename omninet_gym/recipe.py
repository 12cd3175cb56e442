"""A training recipe as data: an ordered tuple of stages, each a named set of deltas from a learning iteration on.

A :class:`Recipe` starts from a task preset (``env_options``: the ``gym.make`` keywords) and lists its
:class:`Stage` s. A stage begins at ``start`` (a learning iteration) and applies, on top of every earlier stage:

* ``rewards``: reward-term weights (a term the preset lacks is added, with its function's default parameters);
* ``env``: ``EnvCfg`` fields by dotted path (``"commands.lin_vel_x"``, ``"terrain.type"``,
  ``"randomization.stand_pose_start_fraction"``, ...): command ranges, start-state mix, terrain;
* ``command_ramp`` / ``takeoff_assist``: the command curriculum and the annealed take-off assist
  (``omninet_gym.mdp.curriculum``), both counted from the stage's start;
* ``algorithm``: ``omninet_rl.config.AlgorithmCfg`` fields (entropy bonus, learning rate, ...);
* ``warm_start``: the demonstration warm start (``omninet_rl.training.start``) before the stage's first iteration.

The env of an iteration is :func:`env_cfg_at`: a pure function of the recipe and the iteration, so a run resumes
anywhere. Iterations become env steps through the runner's own rollout length (``steps_per_iteration``). The
mechanism that runs a recipe is ``omninet_rl.training.recipe``; the declared recipes are
``omninet_gym.tasks.<task>.config.<robot>``.
"""

from __future__ import annotations

import dataclasses
import inspect
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from omninet_gym.config import EnvCfg
from omninet_gym.mdp import rewards as reward_functions

ENV_SECTIONS: tuple[str, ...] = ("commands", "randomization", "terrain", "terminations", "jump", "actions")
"""``EnvCfg`` sections a stage's ``env`` deltas may change (the curriculum has its typed stage fields)."""


@dataclass(frozen=True)
class CommandRamp:
    """Drawn v_x, v_y and yaw-rate commands scaled from ``start_scale`` up to 1 over ``iterations``."""

    start_scale: float
    """Command scale at the stage's first iteration (0 < scale <= 1)."""
    iterations: int
    """Learning iterations over which the scale reaches 1."""


@dataclass(frozen=True)
class TakeoffAssist:
    """At ``fraction`` of the jump lift-offs the base gets the commanded planar velocity and yaw rate, falling
    linearly to none over ``iterations``."""

    fraction: float
    """Share of assisted lift-offs at the stage's first iteration, in (0, 1]."""
    iterations: int
    """Learning iterations over which the share falls to 0."""


@dataclass(frozen=True)
class Stage:
    """One stage of a recipe: what changes from iteration ``start`` on, and why (module docstring)."""

    name: str
    """Short identifier (logged as ``Recipe/stage``)."""
    start: int
    """First learning iteration of the stage."""
    why: str
    """One line: what the stage is for, and where it departs from the paper's Table I, why."""
    rewards: Mapping[str, float] = field(default_factory=dict)
    """Reward-term weights (``omninet_gym.mdp.rewards`` function names)."""
    env: Mapping[str, Any] = field(default_factory=dict)
    """``EnvCfg`` fields by dotted path in ``ENV_SECTIONS``."""
    command_ramp: CommandRamp | None = None
    """A command curriculum from this stage's start (None: the earlier stage's continues)."""
    takeoff_assist: TakeoffAssist | None = None
    """A take-off assist from this stage's start (None: the earlier stage's continues)."""
    algorithm: Mapping[str, Any] = field(default_factory=dict)
    """``omninet_rl.config.AlgorithmCfg`` fields."""
    warm_start: bool = False
    """Clone the scripted hopper into the networks before the stage's first iteration (first stage only)."""


@dataclass(frozen=True)
class Recipe:
    """A whole training run as data: a task preset and its ordered stages."""

    name: str
    """Registry name (``--recipe``)."""
    task: str
    """``jump`` or ``trot``."""
    robot: str
    """Robot name (stage iterations are per robot)."""
    total: int
    """Learning iterations of the whole run."""
    stages: tuple[Stage, ...]
    """Ordered by ``start``; the first starts at 0."""
    env_options: Mapping[str, Any] = field(default_factory=dict)
    """``gym.make`` keywords of the starting env (``rewards``, ``terminations``, ``estimator_xy``, ``commands``)."""
    why: str = ""
    """One line: what the recipe trains."""

    def __post_init__(self) -> None:
        if not self.stages or self.stages[0].start != 0:
            raise ValueError(f"recipe {self.name}: the first stage must start at iteration 0")
        starts = [s.start for s in self.stages]
        if starts != sorted(set(starts)) or starts[-1] >= self.total:
            raise ValueError(f"recipe {self.name}: stage starts must increase strictly and stay below total "
                             f"{self.total}, got {starts}")
        names = [s.name for s in self.stages]
        if len(set(names)) != len(names):
            raise ValueError(f"recipe {self.name}: stage names must be unique, got {names}")
        for s in self.stages[1:]:
            if s.warm_start:
                raise ValueError(f"recipe {self.name}: stage {s.name}: a warm start belongs to the first stage")
        for s in self.stages:
            if not s.why.strip():
                raise ValueError(f"recipe {self.name}: stage {s.name} has no reason (why)")
            for r in (s.command_ramp, s.takeoff_assist):
                if r is not None and r.iterations < 1:
                    raise ValueError(f"recipe {self.name}: stage {s.name}: a ramp needs >= 1 iteration, got {r}")
            if s.command_ramp is not None and not 0.0 < s.command_ramp.start_scale <= 1.0:
                raise ValueError(f"recipe {self.name}: stage {s.name}: start_scale must be in (0, 1]")
            if s.takeoff_assist is not None and not 0.0 < s.takeoff_assist.fraction <= 1.0:
                raise ValueError(f"recipe {self.name}: stage {s.name}: the assisted share must be in (0, 1]")

    def stage_index(self, iteration: int) -> int:
        """Index of the stage that runs ``iteration``."""
        return max(i for i, s in enumerate(self.stages) if s.start <= iteration)

    def end_of(self, index: int) -> int:
        """First iteration after stage ``index``."""
        return self.stages[index + 1].start if index + 1 < len(self.stages) else self.total

    def algorithm_at(self, iteration: int) -> dict[str, Any]:
        """The algorithm fields the stages begun by ``iteration`` set (later stages win)."""
        out: dict[str, Any] = {}
        for s in self.stages[: self.stage_index(iteration) + 1]:
            out.update(s.algorithm)
        return out

    def to_dict(self) -> dict[str, Any]:
        """Plain nested dict (checkpoints, config.yaml); :meth:`from_dict` inverts it."""
        return _plain(dataclasses.asdict(self))

    @classmethod
    def from_dict(cls, d: Mapping[str, Any]) -> Recipe:
        d = dict(d)
        stages = []
        for s in d.pop("stages"):
            s = dict(s)
            ramp, assist = s.pop("command_ramp", None), s.pop("takeoff_assist", None)
            env = {k: tuple(v) if isinstance(v, list) else v for k, v in s.pop("env", {}).items()}
            stages.append(Stage(**s, env=env, command_ramp=None if ramp is None else CommandRamp(**ramp),
                                takeoff_assist=None if assist is None else TakeoffAssist(**assist)))
        return cls(**d, stages=tuple(stages))


def shares_begun_stages(a: Recipe, b: Recipe, iteration: int) -> bool:
    """Whether a run of ``a`` trained up to ``iteration`` is also a run of ``b``: the same task, robot and starting
    options, and the same stages begun by then (start <= ``iteration``; their ``why`` lines aside). Stages after
    ``iteration`` and the totals may differ, so a recipe extended past a checkpoint continues it as if from nothing.
    """
    if (a.task, a.robot, dict(a.env_options)) != (b.task, b.robot, dict(b.env_options)):
        return False

    def begun(r: Recipe) -> list[Stage]:
        return [dataclasses.replace(s, why="") for s in r.stages if s.start <= iteration]

    return begun(a) == begun(b)


def _plain(x: Any) -> Any:
    if isinstance(x, Mapping):
        return {str(k): _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    return x


def _set_path(cfg: EnvCfg, path: str, value: Any) -> EnvCfg:
    """``cfg`` with the dotted field ``path`` set to ``value``; an unknown section or field raises naming it."""
    section, _, name = path.partition(".")
    if section not in ENV_SECTIONS or not name or "." in name:
        raise ValueError(f"stage env delta {path!r}: need '<section>.<field>' with a section of {list(ENV_SECTIONS)}")
    sub = getattr(cfg, section)
    names = {f.name for f in dataclasses.fields(sub)}
    if name not in names:
        raise ValueError(f"stage env delta {path!r}: {type(sub).__name__} has no field {name!r}; "
                         f"valid: {sorted(names)}")
    return dataclasses.replace(cfg, **{section: dataclasses.replace(sub, **{name: value})})


def reward_function_names() -> set[str]:
    """Names a stage's ``rewards`` may use: the public reward functions of ``omninet_gym.mdp.rewards``."""
    return {n for n, f in vars(reward_functions).items() if inspect.isfunction(f)
            and f.__module__ == reward_functions.__name__ and not n.startswith("_")}


def env_cfg_at(recipe: Recipe, base: EnvCfg, iteration: int, steps_per_iteration: int) -> EnvCfg:
    """The env config ``recipe`` trains on at ``iteration``: ``base`` (the recipe's starting preset) with every
    stage begun applied in order.

    Args:
        recipe: the recipe.
        base: the env config of ``recipe.env_options`` (``omninet_gym.factory.make_env_cfg``).
        iteration: a learning iteration >= 0 (past ``recipe.total`` the last stage goes on).
        steps_per_iteration: the runner's rollout length (policy steps per env and iteration).

    Returns:
        A new ``EnvCfg``; ``base`` is not modified.
    """
    if iteration < 0:
        raise ValueError(f"iteration must be >= 0, got {iteration}")
    if steps_per_iteration < 1:
        raise ValueError(f"steps_per_iteration must be >= 1, got {steps_per_iteration}")
    valid_rewards = reward_function_names()
    cfg = dataclasses.replace(base, reward_weights=dict(base.reward_weights))
    for s in recipe.stages[: recipe.stage_index(iteration) + 1]:
        for name, weight in s.rewards.items():
            if name not in valid_rewards:
                raise ValueError(f"recipe {recipe.name}: stage {s.name} weights {name!r}, not a reward function of "
                                 "omninet_gym.mdp.rewards")
            cfg.reward_weights[name] = float(weight)
        for path, value in s.env.items():
            cfg = _set_path(cfg, path, value)
        cur = cfg.curriculum
        if s.command_ramp is not None:
            cur = dataclasses.replace(cur, command_scale_start=s.command_ramp.start_scale,
                                      command_ramp_steps=s.command_ramp.iterations * steps_per_iteration,
                                      command_ramp_origin=s.start * steps_per_iteration)
        if s.takeoff_assist is not None:
            cur = dataclasses.replace(cur, takeoff_assist=s.takeoff_assist.fraction,
                                      takeoff_assist_steps=s.takeoff_assist.iterations * steps_per_iteration,
                                      takeoff_assist_origin=s.start * steps_per_iteration)
        cfg = dataclasses.replace(cfg, curriculum=cur)
    return cfg


def ineffective_deltas(recipe: Recipe, base: EnvCfg, algorithm: Mapping[str, Any] | None = None) -> list[str]:
    """Stage deltas that change nothing (the value already in force when the stage starts): each a message.

    Args:
        recipe: the recipe to check.
        base: its starting env config.
        algorithm: the run's algorithm settings (e.g. ``dataclasses.asdict(AlgorithmCfg())``), against which a first
            algorithm delta is compared; None compares algorithm deltas with earlier stages' only.

    Returns:
        One message per ineffective delta (empty: every delta changes something).
    """
    out: list[str] = []
    alg: dict[str, Any] = dict(algorithm or {})
    for i, s in enumerate(recipe.stages):
        before = base if i == 0 else env_cfg_at(recipe, base, s.start - 1, 1)
        for name, w in s.rewards.items():
            held = before.reward_weights.get(name)
            if held is None:
                term = getattr(before.rewards, name, None)
                held = getattr(term, "weight", 0.0)
            if float(w) == float(held):
                out.append(f"stage {s.name}: reward {name} is already {w}")
        for path, value in s.env.items():
            section, _, name = path.partition(".")
            if getattr(getattr(before, section), name, object()) == value:
                out.append(f"stage {s.name}: {path} is already {value!r}")
        for key, value in s.algorithm.items():
            if key in alg and alg[key] == value:
                out.append(f"stage {s.name}: algorithm {key} is already {value!r}")
            alg[key] = value
        empty = not (s.rewards or s.env or s.algorithm or s.command_ramp or s.takeoff_assist or s.warm_start)
        if empty and i > 0:
            out.append(f"stage {s.name}: changes nothing")
    return out


__all__ = ["ENV_SECTIONS", "CommandRamp", "Recipe", "Stage", "TakeoffAssist", "env_cfg_at", "ineffective_deltas",
           "reward_function_names", "shares_begun_stages"]
