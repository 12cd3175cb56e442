"""Training recipes as data: every declared recipe builds, its stages are ordered, every delta names a real field
and changes something; the env config of an iteration carries exactly the stages begun by it."""

from __future__ import annotations

import dataclasses

import pytest

from omninet_gym.factory import make_env_cfg
from omninet_gym.recipe import (
    CommandRamp,
    Recipe,
    Stage,
    TakeoffAssist,
    env_cfg_at,
    ineffective_deltas,
    shares_begun_stages,
)
from omninet_gym.registry import RECIPES, get_recipe


def _base(recipe: Recipe):
    return make_env_cfg(recipe.task, recipe.robot, **recipe.env_options)


@pytest.mark.parametrize("key", sorted(RECIPES), ids=lambda k: "-".join(k))
def test_every_declared_recipe_builds_and_every_delta_takes_effect(key):
    recipe = RECIPES[key]
    base = _base(recipe)
    starts = [s.start for s in recipe.stages]
    assert starts[0] == 0 and starts == sorted(starts) and starts[-1] < recipe.total
    assert all(s.why for s in recipe.stages)
    assert ineffective_deltas(recipe, base) == []
    for s in recipe.stages:  # each delta names a real field: the config of the stage's start builds
        cfg = env_cfg_at(recipe, base, s.start, 24)
        for path, value in s.env.items():
            section, _, name = path.partition(".")
            assert getattr(getattr(cfg, section), name) == value
        for name, weight in s.rewards.items():
            assert cfg.reward_weights[name] == weight
    assert Recipe.from_dict(recipe.to_dict()) == recipe


def test_an_iteration_carries_the_stages_begun_and_no_later_one():
    r = get_recipe("jump", "go2")
    base = _base(r)
    by = {s.name: s for s in r.stages}
    before = env_cfg_at(r, base, by["progress"].start - 1, 24)
    at = env_cfg_at(r, base, by["progress"].start, 24)
    assert "stand_quiet" not in before.reward_weights and at.reward_weights["stand_quiet"] == -1.0
    assert before.reward_weights["lin_vel_tracking"] == 3.0  # the omni stage's, kept
    assert before.commands.lin_vel_x == (-0.3, 2.0) and base.commands.lin_vel_x == (0.0, 0.0)
    late = env_cfg_at(r, base, r.total + 100, 24)  # past the end: the last stage goes on
    assert late.terrain.type == "rough" and late.reward_weights["stand_quiet"] == -2.0
    assert late.commands.stand_starts_at_rest_only
    # ramps are counted from their stage's start, in the runner's steps per iteration
    omni = by["omni"]
    c = env_cfg_at(r, base, omni.start, 10).curriculum
    assert c.command_ramp_origin == omni.start * 10 and c.command_ramp_steps == 500 * 10
    assert c.takeoff_assist_origin == omni.start * 10 and c.takeoff_assist_steps == 800 * 10
    assert base.curriculum.takeoff_assist == 0.0  # the base is untouched


def _recipe(*stages: Stage, total: int = 10) -> Recipe:
    return Recipe(name="t", task="jump", robot="go2", total=total, stages=stages)


def test_bad_recipes_are_refused_naming_the_problem():
    s0 = Stage("a", 0, why="x")
    with pytest.raises(ValueError, match="first stage must start at iteration 0"):
        _recipe(Stage("a", 1, why="x"))
    with pytest.raises(ValueError, match="increase strictly"):
        _recipe(s0, Stage("b", 5, why="x"), Stage("c", 5, why="x"))
    with pytest.raises(ValueError, match="below total"):
        _recipe(s0, Stage("b", 10, why="x"))
    with pytest.raises(ValueError, match="no reason"):
        _recipe(Stage("a", 0, why=" "))
    with pytest.raises(ValueError, match="unique"):
        _recipe(s0, Stage("a", 3, why="x"))
    with pytest.raises(ValueError, match="warm start belongs to the first stage"):
        _recipe(s0, Stage("b", 3, why="x", warm_start=True))
    with pytest.raises(ValueError, match="start_scale"):
        _recipe(Stage("a", 0, why="x", command_ramp=CommandRamp(0.0, 10)))
    with pytest.raises(ValueError, match="assisted share"):
        _recipe(Stage("a", 0, why="x", takeoff_assist=TakeoffAssist(1.5, 10)))
    base = make_env_cfg("jump", "go2")
    with pytest.raises(ValueError, match="CommandsCfg has no field 'lin_vel_z'"):
        env_cfg_at(_recipe(Stage("a", 0, why="x", env={"commands.lin_vel_z": 1.0})), base, 0, 24)
    with pytest.raises(ValueError, match="section"):
        env_cfg_at(_recipe(Stage("a", 0, why="x", env={"curriculum.takeoff_assist": 0.5})), base, 0, 24)
    with pytest.raises(ValueError, match="not a reward function"):
        env_cfg_at(_recipe(Stage("a", 0, why="x", rewards={"jump_higher": 1.0})), base, 0, 24)


def test_a_stage_that_changes_nothing_is_found():
    base = make_env_cfg("jump", "go2")
    r = _recipe(Stage("a", 0, why="x", rewards={"successful_jump": 20.0}, env={"terrain.type": "flat"}),
                Stage("b", 2, why="x", rewards={"stand_quiet": -1.0}, algorithm={"entropy_coef": 0.01}),
                Stage("c", 4, why="x", rewards={"stand_quiet": -1.0}, algorithm={"entropy_coef": 0.01}),
                Stage("d", 6, why="x"))
    found = ineffective_deltas(r, base)
    assert "stage a: reward successful_jump is already 20.0" in found  # Table I's own weight
    assert "stage a: terrain.type is already 'flat'" in found
    assert "stage c: reward stand_quiet is already -1.0" in found
    assert "stage c: algorithm entropy_coef is already 0.01" in found
    assert "stage d: changes nothing" in found
    assert not any(m.startswith("stage b") for m in found)


def test_env_cfg_at_leaves_the_recipe_and_base_alone():
    r = get_recipe("jump", "go2")
    base = _base(r)
    snapshot = dataclasses.replace(base, reward_weights=dict(base.reward_weights))
    env_cfg_at(r, base, r.total - 1, 24)
    assert base == snapshot


def test_a_recipe_extended_past_an_iteration_shares_the_stages_begun_by_then():
    omni = RECIPES[("jump", "go2", "omni")]
    last = omni.stages[-1]
    extra = Stage("later", omni.total, why="x", rewards={"flight_tuck": 30.0})
    longer = dataclasses.replace(omni, name="longer", total=omni.total + 100, stages=(*omni.stages, extra))
    assert shares_begun_stages(omni, longer, omni.total - 1)  # the whole of omni, then more
    assert not shares_begun_stages(omni, longer, omni.total)  # `later` has begun in one of them only
    reworded = dataclasses.replace(last, why="another line")
    assert shares_begun_stages(omni, dataclasses.replace(omni, stages=(*omni.stages[:-1], reworded)), last.start)
    moved = dataclasses.replace(last, start=last.start + 10)
    moved_recipe = dataclasses.replace(omni, stages=(*omni.stages[:-1], moved))
    assert shares_begun_stages(omni, moved_recipe, last.start - 1) and not shares_begun_stages(omni, moved_recipe,
                                                                                                 last.start)
    other_start = dataclasses.replace(longer, env_options={**omni.env_options, "rewards": "authors"})
    assert not shares_begun_stages(omni, other_start, 0)


def test_the_aliengo_recipe_is_the_go2_one_without_its_last_stage_the_bounded_std():
    go2, aliengo = get_recipe("jump", "go2"), get_recipe("jump", "aliengo")
    quiet = next(s for s in go2.stages if s.name == "quiet_stand")
    starts = next(s for s in go2.stages if s.name == "stand_starts")
    assert quiet.rewards["stand_height"] < 0.0 and quiet.rewards["fall"] == -200.0  # costs, not bonuses
    assert starts.rewards["jump_idle"] == -4.0
    last = go2.stages[-1]
    assert last.name == "steady" and 0.0 < last.algorithm["policy_std_max"] < 0.46  # below the earlier stages' std
    assert go2.total > last.start
    def unstarted(stages):  # the same stages, each robot with its own start iterations
        return [dataclasses.replace(s, start=0) for s in stages]

    assert unstarted(aliengo.stages) == unstarted(go2.stages[:-1])
    assert aliengo.stages[-1].name == "stand_starts" and aliengo.total > aliengo.stages[-1].start
