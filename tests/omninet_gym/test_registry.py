"""The registry the task folders fill: every id built from its declared class, refusals that name the problem."""

import dataclasses

import gymnasium as gym
import pytest

from omninet_gym.registry import DEFAULT_RECIPE, RECIPES, TASK_IDS, get_recipe, register_task, task_id, variant_cfg
from omninet_gym.tasks.jump.config.go2 import GO2_JUMP, Go2JumpEnvCfg, Go2JumpPlayEnvCfg


def test_every_id_is_registered_with_gymnasium_and_its_entry():
    for env_id, entry in TASK_IDS.items():
        spec = gym.spec(env_id)
        assert spec.kwargs["task"] == entry.task and spec.kwargs["robot"] == entry.robot
        assert spec.kwargs["play"] is entry.play and spec.kwargs.get("recipe") == entry.recipe
    assert TASK_IDS["OmniJump-Go2-Play-v0"].cfg_cls is Go2JumpPlayEnvCfg
    assert TASK_IDS["OmniJump-Go2-Omni-v0"].recipe == GO2_JUMP.name


def test_each_robot_folder_declares_its_default_recipe():
    assert DEFAULT_RECIPE == {("jump", "go2"): "omni", ("jump", "aliengo"): "omni"}
    assert get_recipe("jump", "go2") is GO2_JUMP is RECIPES[("jump", "go2", "omni")]
    assert isinstance(variant_cfg("jump", "go2"), Go2JumpEnvCfg)


def test_refusals_name_the_problem():
    with pytest.raises(TypeError, match="EnvCfg subclass"):
        register_task("OmniJump-Nothing-v0", dict)
    with pytest.raises(ValueError, match="already registered"):
        register_task("OmniJump-Go2-v0", Go2JumpPlayEnvCfg, play=True)
    with pytest.raises(ValueError, match=r"valid: \['athletic', 'omni', 'paper'\]"):
        get_recipe("jump", "go2", "backflip")
    with pytest.raises(ValueError, match="has no recipes"):
        get_recipe("trot", "go2")
    with pytest.raises(ValueError, match="unknown robot"):
        task_id("jump", "spot")


def test_registering_again_the_same_entry_is_a_no_op():
    before = dict(TASK_IDS)
    register_task("OmniJump-Go2-v0", Go2JumpEnvCfg)
    assert TASK_IDS == before


def test_a_declared_config_is_a_fresh_instance_each_time():
    a, b = variant_cfg("jump", "go2"), variant_cfg("jump", "go2")
    a.commands.height = (0.1, 0.2)
    assert b.commands.height != (0.1, 0.2) and dataclasses.is_dataclass(b)
