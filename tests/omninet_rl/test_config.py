"""TrainCfg: presets, validation, round trip, and the rsl-rl dict it produces."""

from __future__ import annotations

import pytest
import yaml

from omninet_rl.config import TrainCfg, make_train_cfg, native_bf16


def test_presets():
    paper, cpu = make_train_cfg("paper"), make_train_cfg("cpu")
    assert (paper.num_envs, paper.max_iterations, paper.algorithm.use_mixed_precision) == (4096, 5000, False)
    assert (cpu.num_envs, cpu.algorithm.use_mixed_precision) == (1024, native_bf16())  # bf16 only where native
    assert paper.algorithm.estimator_beta == 0.5 and paper.num_steps_per_env == 24
    assert make_train_cfg("cpu", num_envs=64, seed=None).num_envs == 64  # None keeps the preset value
    trot = make_train_cfg("trot")
    assert (trot.task, trot.num_envs, trot.critic_warmup_iterations) == ("trot", 512, 20)
    with pytest.raises(ValueError, match="use --task trot"):
        make_train_cfg("trot", task="jump")
    with pytest.raises(ValueError, match="unknown preset 'omni'"):  # the omnidirectional jump is a recipe now
        make_train_cfg("omni")
    for cfg in (cpu, trot):  # the rsl-rl dict and the YAML dump stay plain data
        d = cfg.to_rsl_rl()
        assert yaml.safe_load(yaml.safe_dump(d)) == d
        assert TrainCfg.from_dict(yaml.safe_load(yaml.safe_dump(cfg.to_dict()))).to_rsl_rl() == d


def test_rsl_rl_dict_is_the_paper_architecture():
    d = make_train_cfg("paper").to_rsl_rl()
    assert d["obs_groups"]["critic"] == ["estimator_target", "policy", "height_scan"]
    assert d["obs_groups"]["estimator"] == ["history"] and d["obs_groups"]["actor"] == ["policy"]
    assert d["actor"]["hidden_dims"] == [512, 256, 128] and d["critic"]["hidden_dims"] == [512, 256, 128]
    assert d["actor"]["estimator_hidden_dims"] == [258, 128] and d["actor"]["estimator_activation"] == "relu"
    assert d["algorithm"]["class_name"] == "omninet.EstimatorPPO"
    assert d["algorithm"]["estimator_beta"] == 0.5 and d["algorithm"]["num_mini_batches"] == 4
    assert yaml.safe_load(yaml.safe_dump(d)) == d  # plain data only


def test_round_trip_and_validation():
    cfg = make_train_cfg("cpu", obs_variant="only-vel")
    assert TrainCfg.from_dict(cfg.to_dict()) == cfg
    for bad, match in (({"robot": "spot"}, "unknown robot"), ({"obs_variant": "x"}, "obs_variant"),
                       ({"num_envs": 0}, "num_envs")):
        with pytest.raises(ValueError, match=match):
            make_train_cfg("paper", **bad)
    with pytest.raises(ValueError, match="unknown TrainCfg field"):
        make_train_cfg("paper", betaa=1)
    with pytest.raises(ValueError, match="unknown preset"):
        make_train_cfg("gpu")
    cfg = make_train_cfg("paper")
    cfg.algorithm.estimator_beta = 1.5
    with pytest.raises(ValueError, match="estimator_beta"):
        cfg.validate()


def test_task_and_robot_names_are_the_envs():
    from omninet_robots import ROBOTS as SPECS

    from omninet_gym.registry import task_names
    from omninet_rl.config import ROBOTS, TASKS

    assert list(TASKS) == task_names() and set(ROBOTS) == set(SPECS)
