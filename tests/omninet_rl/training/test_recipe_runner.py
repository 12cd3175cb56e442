"""Running a recipe: every declared recipe's stages on the dummy env (compressed to one iteration each), the
algorithm deltas on the running PPO, the recipe in the checkpoint, and a resume in the middle of a recipe."""

from __future__ import annotations

import contextlib
import dataclasses
import io

import pytest
import torch

from omninet_gym.factory import make_env_cfg
from omninet_gym.recipe import Recipe, Stage
from omninet_gym.registry import RECIPES
from omninet_rl.checkpoints import read_checkpoint
from omninet_rl.config import make_train_cfg
from omninet_rl.training.recipe import RECIPE_KEY, apply_algorithm, check_algorithm_deltas, plan_recipe, run_recipe
from tests.omninet_rl.dummy_env import make_dummy_env
from tests.omninet_rl.helpers import make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def compressed(recipe: Recipe) -> Recipe:
    """The recipe with stage k starting at iteration k (same deltas), no warm start."""
    stages = tuple(dataclasses.replace(s, start=k, warm_start=False) for k, s in enumerate(recipe.stages))
    return dataclasses.replace(recipe, stages=stages, total=len(stages) + 1)


def _run(recipe: Recipe, tmp_path, end: int, runner=None):
    cfg = small_cfg(num_envs=8, robot=recipe.robot)
    runner = runner or make_runner(cfg, log_dir=tmp_path)
    runner.metadata[RECIPE_KEY] = recipe.to_dict()
    built: list[tuple[int, object]] = []

    def build(env_cfg, stage):
        built.append((stage, env_cfg))
        return make_dummy_env(num_envs=8, robot=recipe.robot, cfg=env_cfg)

    base = make_env_cfg(recipe.task, recipe.robot, **recipe.env_options)
    with contextlib.redirect_stdout(io.StringIO()) as out:
        segments = run_recipe(runner, recipe, base, build, end, init_at_random_ep_len=False)
    return runner, segments, built, out.getvalue()


@pytest.mark.parametrize("key", sorted(RECIPES), ids=lambda k: "-".join(k))
def test_every_declared_recipe_runs_stage_by_stage(key, tmp_path, one_thread):
    recipe = compressed(RECIPES[key])
    runner, segments, built, out = _run(recipe, tmp_path, recipe.total)
    assert [s["stage"] for s in segments] == [s.name for s in recipe.stages]
    assert segments[-1]["last"] == recipe.total - 1 and runner.current_learning_iteration == recipe.total
    changes_env = [k for k, s in enumerate(recipe.stages)
                   if k == 0 or s.rewards or s.env or s.command_ramp or s.takeoff_assist]
    assert [i for i, _ in built] == changes_env  # a new env where a stage changes it, none for algorithm deltas
    assert f"stage {len(recipe.stages)}/{len(recipe.stages)}" in out
    ckpt = read_checkpoint(tmp_path / f"model_{recipe.total - 1}.pt")
    assert Recipe.from_dict(ckpt["omninet"][RECIPE_KEY]) == recipe
    assert runner.alg.entropy_coef == recipe.algorithm_at(recipe.total).get("entropy_coef", 0.01)
    assert runner.alg.estimator_learning_rate == recipe.algorithm_at(recipe.total).get("estimator_learning_rate")
    own_height = bool(recipe.algorithm_at(recipe.total).get("estimator_height_network"))
    assert (runner.alg.actor.height_estimator is not None) == own_height
    assert ckpt["omninet"]["actor_cfg"].get("height_network", False) == own_height


def test_a_resume_in_the_middle_continues_the_recipe(tmp_path, one_thread):
    recipe = compressed(RECIPES[("jump", "go2", "omni")])
    runner, segments, _, _ = _run(recipe, tmp_path / "a", 3)
    assert runner.current_learning_iteration == 3 and [s["stage"] for s in segments] == ["in_place", "omni", "progress"]
    fresh = make_runner(small_cfg(num_envs=8), log_dir=tmp_path / "b")
    fresh.load(str(tmp_path / "a" / "model_2.pt"))
    assert fresh.current_learning_iteration == 3
    fresh, segments, built, _ = _run(recipe, tmp_path / "b", recipe.total, runner=fresh)
    assert segments[0]["stage"] == "quiet_stand" and built[0][0] == 3
    assert fresh.alg.entropy_coef == 0.0025  # the progress stage's, re-applied on the resume


def test_algorithm_deltas_are_checked_and_applied():
    bad = Recipe(name="t", task="jump", robot="go2", total=4,
                 stages=(Stage("a", 0, why="x"), Stage("b", 2, why="x", algorithm={"entropy": 0.1})))
    with pytest.raises(ValueError, match="AlgorithmCfg has no field 'entropy'"):
        check_algorithm_deltas(bad)
    frozen = dataclasses.replace(bad, stages=(bad.stages[0], Stage("b", 2, why="x", algorithm={"num_mini_batches": 2})))
    with pytest.raises(ValueError, match="cannot change during a run"):
        check_algorithm_deltas(frozen)
    runner = make_runner(small_cfg(num_envs=8))
    lr = runner.alg.learning_rate
    apply_algorithm(runner.alg, {"learning_rate": 5e-4, "entropy_coef": 0.002, "desired_kl": 0.02}, at_stage_start=False)
    assert runner.alg.learning_rate == lr and runner.alg.entropy_coef == 0.002 and runner.alg.desired_kl == 0.02
    apply_algorithm(runner.alg, {"learning_rate": 5e-4}, at_stage_start=True)
    assert runner.alg.learning_rate == 5e-4


def _fake_checkpoint(path, recipe: Recipe, iteration: int):
    torch.save({"iter": iteration, "actor_state_dict": {}, "omninet": {RECIPE_KEY: recipe.to_dict()}}, path)
    return path


def test_a_recipe_s_later_stages_follow_a_checkpoint_at_its_end_with_their_own_lengths(tmp_path, monkeypatch):
    """A checkpoint of an older, longer timing goes on with the named recipe's stages past those it shares."""
    omni = RECIPES[("jump", "go2", "omni")]
    athletic = RECIPES[("jump", "go2", "athletic")]
    older = dataclasses.replace(omni, total=omni.total + 600, stages=tuple(
        dataclasses.replace(s, start=s.start + 600 * (i > 0)) for i, s in enumerate(omni.stages)))
    end = _fake_checkpoint(tmp_path / "end.pt", older, older.total - 1)
    went_on = plan_recipe("jump", "go2", "athletic", {}, end, 24, log=lambda _: None).recipe
    new = athletic.stages[len(omni.stages):]
    assert went_on.stages[:len(omni.stages)] == older.stages and went_on.stages[len(omni.stages)].start == older.total
    assert [s.start - older.total for s in went_on.stages[len(omni.stages):]] == [s.start - new[0].start for s in new]
    assert went_on.total - older.total == athletic.total - new[0].start
    # the same starting options but no stage name in common: another recipe altogether, not a continuation
    other = dataclasses.replace(athletic, name="other", stages=tuple(
        dataclasses.replace(s, name=f"other_{s.name}") for s in athletic.stages))
    monkeypatch.setitem(RECIPES, ("jump", "go2", "other"), other)
    with pytest.raises(ValueError, match="resume it without --recipe"):
        plan_recipe("jump", "go2", "other", {}, end, 24, log=lambda _: None)


def test_a_resume_follows_a_declared_recipe_that_extends_the_checkpoints(tmp_path, monkeypatch):
    omni = RECIPES[("jump", "go2", "omni")]
    extra = Stage("later", omni.total, why="x", rewards={"flight_tuck": 30.0})
    longer = dataclasses.replace(omni, name="longer", total=omni.total + 100, stages=(*omni.stages, extra))
    monkeypatch.setitem(RECIPES, ("jump", "go2", "longer"), longer)
    end = _fake_checkpoint(tmp_path / "end.pt", omni, omni.total - 1)
    said: list[str] = []
    plan = plan_recipe("jump", "go2", "longer", {}, end, 24, log=said.append)
    assert plan.recipe == longer and "continuing under it" in said[0]
    assert plan.first_env_cfg.reward_weights["flight_tuck"] == 30.0
    assert plan_recipe("jump", "go2", None, {}, end, 24, log=said.append).recipe == omni  # no --recipe: its own
    # past the point where the two part, naming the other recipe is refused; without a name the checkpoint's goes on
    parted = (omni.stages[-2].start + omni.stages[-1].start) // 2  # the last stage moved earlier
    moved = dataclasses.replace(longer, stages=(*omni.stages[:-1], dataclasses.replace(omni.stages[-1], start=parted),
                                                extra))
    monkeypatch.setitem(RECIPES, ("jump", "go2", "longer"), moved)
    inside = _fake_checkpoint(tmp_path / "inside.pt", omni, parted + 10)
    with pytest.raises(ValueError, match="resume it without --recipe"):
        plan_recipe("jump", "go2", "longer", {}, inside, 24, log=said.append)
    # at the checkpoint recipe's end, the named recipe's stages past that end follow the checkpoint's own stages
    went_on = plan_recipe("jump", "go2", "longer", {}, end, 24, log=said.append).recipe
    assert went_on.name == "longer" and went_on.stages == (*omni.stages, extra) and went_on.total == longer.total
    assert "continuing with 'longer''s stages from iteration" in said[-1]
    only_moved = dataclasses.replace(moved, stages=moved.stages[:-1], total=omni.total)  # nothing past the end
    monkeypatch.setitem(RECIPES, ("jump", "go2", "longer"), only_moved)
    with pytest.raises(ValueError, match="resume it without --recipe"):
        plan_recipe("jump", "go2", "longer", {}, end, 24, log=said.append)
    stored_old = dataclasses.replace(omni, stages=(*omni.stages[:-1], dataclasses.replace(omni.stages[-1],
                                                                                        rewards={"stand_quiet": -3.0})))
    old = _fake_checkpoint(tmp_path / "old.pt", stored_old, omni.total - 1)
    assert plan_recipe("jump", "go2", None, {}, old, 24, log=said.append).recipe == stored_old
    assert "continuing the checkpoint's" in said[-1]


def test_a_stage_with_a_command_field_out_of_range_is_refused_before_the_run(monkeypatch):
    omni = RECIPES[("jump", "go2", "omni")]
    bad = Stage("low", omni.total, why="x", env={"commands.stand_start_height": (0.20, 0.50)})
    monkeypatch.setitem(RECIPES, ("jump", "go2", "bad"), dataclasses.replace(
        omni, name="bad", total=omni.total + 10, stages=(*omni.stages, bad)))
    with pytest.raises(ValueError, match="stage low: commands: stand_start_height must be a range"):
        plan_recipe("jump", "go2", "bad", {}, None, 24)


@pytest.mark.parametrize("preset", ["paper", "cpu"])
@pytest.mark.parametrize("key", sorted(RECIPES))
def test_every_declared_recipe_passes_the_check_against_each_presets_algorithm(key, preset):
    task, robot, name = key
    plan_recipe(task, robot, name, {}, None, 24, algorithm=make_train_cfg(preset, robot=robot).algorithm)


def test_a_first_algorithm_delta_equal_to_the_runs_value_is_refused(monkeypatch):
    omni = RECIPES[("jump", "go2", "omni")]
    cfg = small_cfg()
    same = Stage("same", omni.total, why="x", algorithm={"clip_param": cfg.algorithm.clip_param})
    monkeypatch.setitem(RECIPES, ("jump", "go2", "same"), dataclasses.replace(
        omni, name="same", total=omni.total + 10, stages=(*omni.stages, same)))
    plan_recipe("jump", "go2", "same", {}, None, 24)  # without the run's values: nothing to compare with
    with pytest.raises(ValueError, match=f"stage same: algorithm clip_param is already {cfg.algorithm.clip_param}"):
        plan_recipe("jump", "go2", "same", {}, None, 24, algorithm=cfg.algorithm)
