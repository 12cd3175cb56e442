"""Runs a training recipe (``omninet_gym.recipe``): stage by stage, one env per stage, on one runner.

At each stage boundary the env is rebuilt from ``env_cfg_at`` (command ranges, rewards, start-state mix and terrain
are construction-time parts of the env), the algorithm deltas are set on the runner's PPO, and rsl-rl's loop runs
the stage's iterations; rsl-rl saves a checkpoint at the end of each. The recipe travels in every checkpoint's
metadata, so ``--resume`` continues the recipe the run started with, at the checkpoint's iteration.
"""

from __future__ import annotations

import dataclasses
import os
import time
from collections.abc import Callable
from typing import Any

from omninet_gym.config import EnvCfg
from omninet_gym.factory import make_env_cfg
from omninet_gym.mdp.commands import check_commands_cfg
from omninet_gym.recipe import Recipe, env_cfg_at, ineffective_deltas, shares_begun_stages
from omninet_gym.registry import RECIPES, get_recipe
from omninet_rl.checkpoints import CHECKPOINT_KEY, read_checkpoint
from omninet_rl.config import AlgorithmCfg
from omninet_rl.rsl.vecenv import OmniNetVecEnv

STAGE_ALGORITHM_FIELDS: tuple[str, ...] = ("entropy_coef", "learning_rate", "estimator_learning_rate", "desired_kl",
                                           "clip_param", "value_loss_coef", "estimator_beta", "max_grad_norm",
                                           "num_learning_epochs", "estimator_height_network",
                                           "height_network_learning_rate", "policy_std_max")
"""``AlgorithmCfg`` fields a stage may change in a running PPO (the others shape the optimizer or the storage)."""

RECIPE_KEY = "recipe"
"""Key of the recipe (``Recipe.to_dict()``) in checkpoint metadata."""


def check_algorithm_deltas(recipe: Recipe) -> None:
    """Refuse a stage algorithm delta that names no ``AlgorithmCfg`` field or one a running PPO cannot change."""
    names = {f.name for f in dataclasses.fields(AlgorithmCfg)}
    for s in recipe.stages:
        for key in s.algorithm:
            if key not in names:
                raise ValueError(f"recipe {recipe.name}: stage {s.name}: AlgorithmCfg has no field {key!r}")
            if key not in STAGE_ALGORITHM_FIELDS:
                raise ValueError(f"recipe {recipe.name}: stage {s.name}: {key!r} cannot change during a run; "
                                 f"stages may set {list(STAGE_ALGORITHM_FIELDS)}")


def apply_algorithm(alg: Any, deltas: dict[str, Any], at_stage_start: bool) -> None:
    """Set a stage's algorithm ``deltas`` on a running ``EstimatorPPO``. The learning rate is set only when the
    stage starts (the KL schedule adapts it afterwards, also across a resume)."""
    for key, value in deltas.items():
        if key == "learning_rate":
            if at_stage_start:
                alg.set_learning_rate(float(value))
        elif key == "estimator_learning_rate":
            alg.set_estimator_learning_rate(None if value is None else float(value))
        elif key == "estimator_height_network":
            if value:
                alg.enable_height_network()
            elif alg.actor.height_estimator is not None:
                raise ValueError("estimator_height_network: a height network, once attached, stays")
        elif key == "height_network_learning_rate":
            alg.set_height_network_learning_rate(None if value is None else float(value))
        elif key == "policy_std_max":
            alg.set_policy_std_max(None if value is None else float(value))
        elif key == "entropy_coef":
            alg.entropy_coef = float(value)
        else:
            setattr(alg, key, value)


@dataclasses.dataclass(frozen=True)
class RecipePlan:
    """A recipe resolved for one invocation: the recipe (the checkpoint's own on a resume), its starting env config
    and the env config of the first iteration this invocation runs."""

    recipe: Recipe
    base: EnvCfg
    first_env_cfg: EnvCfg


def plan_recipe(task: str, robot: str, name: str | None, env_options: dict[str, Any],
                resume: str | os.PathLike | None, steps_per_iteration: int, log: Callable[[str], None] = print,
                algorithm: AlgorithmCfg | None = None) -> RecipePlan:
    """The recipe a run follows, checked: the declared recipe ``name`` (None: the task's default); on a resume the
    checkpoint's (its whole state), or the declared one where the checkpoint's run is also a run of it
    (``_resumed_recipe``); ``env_options`` (``gym.make`` keywords, e.g. command-line flags) override the recipe's
    starting options.

    Args:
        steps_per_iteration: the runner's steps per env and iteration (stage iterations into env steps).
        algorithm: the algorithm settings the recipe's algorithm deltas are checked against (the preset's; None:
            each delta against the earlier stages' only).

    Returns:
        The plan: the recipe, its starting env config and the env config of the first iteration to run.

    Raises:
        ValueError: a delta names no field or changes nothing, or a stage's stand-start command fields are out of
            range; ``name`` cannot continue the checkpoint (``_resumed_recipe``).
    """
    recipe = get_recipe(task, robot, name)
    start = 0
    if resume is not None:
        loaded = read_checkpoint(resume)
        start = int(loaded["iter"]) + 1
        stored = loaded.get(CHECKPOINT_KEY, {}).get(RECIPE_KEY)
        if stored is not None:
            named = None if name is None else recipe
            recipe = _resumed_recipe(Recipe.from_dict(stored), named, start - 1, str(resume), log)
    base = make_env_cfg(task, robot, **{**recipe.env_options, **env_options})
    check_algorithm_deltas(recipe)
    idle = ineffective_deltas(recipe, base, None if algorithm is None else dataclasses.asdict(algorithm))
    if idle:
        raise ValueError(f"recipe {recipe.name}: stage deltas that change nothing: {'; '.join(idle)}")
    for stage in recipe.stages:  # a stage's bad command field fails now, not when the stage's env is built
        try:
            check_commands_cfg(env_cfg_at(recipe, base, stage.start, steps_per_iteration).commands)
        except ValueError as e:
            raise ValueError(f"recipe {recipe.name}: stage {stage.name}: {e}") from None
    return RecipePlan(recipe, base, env_cfg_at(recipe, base, start, steps_per_iteration))


def _resumed_recipe(kept: Recipe, named: Recipe | None, iteration: int, where: str,
                    log: Callable[[str], None]) -> Recipe:
    """The recipe a resume after ``iteration`` follows.

    Args:
        kept: the checkpoint's recipe.
        named: the recipe the user named (None: the checkpoint's recipe as declared now, where it still is).
        iteration: the checkpoint's last iteration.

    Returns:
        The declared recipe where the checkpoint's run is also a run of it (``shares_begun_stages``: only stages not
        begun yet differ, e.g. stages appended); for a checkpoint at its own recipe's end and a ``named`` recipe
        that goes past that end, the checkpoint's stages followed by ``named``'s stages from there on
        (``_continuation``); else the checkpoint's own version.

    Raises:
        ValueError: ``named`` is another recipe whose stages begun by ``iteration`` differ from the checkpoint's and
            that adds no stage past the checkpoint recipe's end.
    """
    declared = named if named is not None else RECIPES.get((kept.task, kept.robot, kept.name), kept)
    if kept == declared:
        return kept
    if shares_begun_stages(kept, declared, iteration):
        log(f"[omninet] {where} (recipe {kept.name!r}, iteration {iteration}): the declared recipe {declared.name!r} "
            "has the same stages up to there; continuing under it, as its run from nothing would")
        return declared
    if named is not None and named.name != kept.name:
        if iteration >= kept.total - 1 and (later := _continuation(kept, named)) is not None:
            log(f"[omninet] {where} (recipe {kept.name!r}, iteration {iteration}) is at its recipe's end, whose "
                f"stages differ from {named.name!r}'s: continuing with {named.name!r}'s stages from iteration "
                f"{kept.total} on ({', '.join(st.name for st in later.stages if st.start >= kept.total)})")
            return later
        raise ValueError(f"--recipe {named.name}: {where} is a run of recipe {kept.name!r}, whose stages up to its "
                         f"iteration {iteration} differ from {named.name!r}'s; resume it without --recipe, or start "
                         f"{named.name!r} from nothing")
    log(f"[omninet] {where} carries its own version of recipe {kept.name!r}, which differs from the declared one in "
        f"the stages begun by iteration {iteration}: continuing the checkpoint's")
    return kept


def _continuation(kept: Recipe, named: Recipe) -> Recipe | None:
    """``kept``'s stages, then ``named``'s stages past the last one whose name ``kept`` also has, each as long as
    ``named`` declares it and the first starting at ``kept.total``, as recipe ``named.name`` (None where the two
    differ in task, robot or starting options, share no stage name, or ``named`` has no stage past those)."""
    if (kept.task, kept.robot, dict(kept.env_options)) != (named.task, named.robot, dict(named.env_options)):
        return None
    names = {st.name for st in kept.stages}
    shared = [i for i, st in enumerate(named.stages) if st.name in names]
    later = named.stages[shared[-1] + 1:] if shared else ()
    if not later:  # nothing past the shared stages, or nothing shared (another recipe altogether)
        return None
    shift = kept.total - later[0].start
    later = tuple(dataclasses.replace(st, start=st.start + shift) for st in later)
    why = f"{kept.name!r} as the checkpoint ran it, then {named.name!r}'s later stages from iteration {kept.total} on"
    return dataclasses.replace(named, stages=(*kept.stages, *later), total=named.total + shift, why=why)


def run_recipe(runner: Any, recipe: Recipe, base: EnvCfg, build_env: Callable[[EnvCfg, int], Any], end: int,
               env_cfg: EnvCfg | None = None, warm_start: Callable[[Any], Any] | None = None,
               init_at_random_ep_len: bool = True, log: Callable[[str], None] = print,
               on_segment: Callable[[list[dict]], None] | None = None) -> list[dict]:
    """Train ``runner`` through ``recipe`` from its current iteration up to (not including) ``end``.

    Args:
        runner: an ``OmniNetRunner`` (its env is replaced where the recipe's env differs from ``env_cfg``).
        recipe: the recipe.
        base: the env config of ``recipe.env_options``.
        build_env: ``(cfg, stage_index) -> env``, a new env for a stage (the runner's is closed when replaced).
        end: first iteration not to run (past ``recipe.total`` the last stage goes on).
        env_cfg: the config of the runner's current env (None: unknown, it is replaced).
        warm_start: called with the runner before a ``warm_start`` stage's first iteration (None: skipped).
        init_at_random_ep_len: rsl-rl's staggered episode starts, at every stage start.
        log: console output.
        on_segment: called with the segments so far after each one.

    Returns:
        One dict per stage segment run: name, first and last iteration, env steps and wall-clock seconds.
    """

    check_algorithm_deltas(recipe)
    steps = int(runner.cfg["num_steps_per_env"])
    num_envs = int(runner.env.num_envs)
    segments: list[dict] = []
    while runner.current_learning_iteration < end:
        it = runner.current_learning_iteration
        i = recipe.stage_index(it)
        stage = recipe.stages[i]
        stop = end if i + 1 == len(recipe.stages) else min(recipe.end_of(i), end)
        want = env_cfg_at(recipe, base, it, steps)
        if want != env_cfg:
            old = runner.env
            runner.env = OmniNetVecEnv(build_env(want, i))
            old.close()
            env_cfg = want
            runner.metadata["deployment_info"] = runner.env.deployment_info() or runner.metadata["deployment_info"]
        unwrapped = getattr(runner.env.env, "unwrapped", runner.env.env)
        if hasattr(unwrapped, "set_training_step"):
            unwrapped.set_training_step(it * steps)
        apply_algorithm(runner.alg, recipe.algorithm_at(it), at_stage_start=it == stage.start)
        if stage.warm_start and it == stage.start and warm_start is not None:
            warm_start(runner)
        log(f"[omninet] recipe {recipe.name} ({recipe.robot}): stage {i + 1}/{len(recipe.stages)} {stage.name}, "
            f"iterations {it}..{stop - 1}")
        if hasattr(runner, "extra_scalars"):
            runner.extra_scalars["Recipe/stage"] = float(i)
        t0 = time.time()
        runner.learn(stop - it, init_at_random_ep_len=init_at_random_ep_len)
        runner.current_learning_iteration = stop  # rsl-rl leaves it at the last iteration run
        segments.append({"stage": stage.name, "first": it, "last": stop - 1,
                         "env_steps": (stop - it) * steps * num_envs, "wall_s": round(time.time() - t0, 1)})
        if on_segment is not None:
            on_segment(segments)
    return segments


__all__ = ["RECIPE_KEY", "STAGE_ALGORITHM_FIELDS", "RecipePlan", "apply_algorithm", "check_algorithm_deltas",
           "plan_recipe", "run_recipe"]
