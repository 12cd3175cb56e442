"""The bound on the policy's std (``AlgorithmCfg.policy_std_max``): a larger std is clamped when the bound is set,
after every optimizer step, a checkpoint load and ``set_policy_std``; a smaller one is left alone; the bound is a
stage delta a running PPO takes."""

from __future__ import annotations

from typing import Any, cast

import pytest
import torch

from omninet_rl.training.recipe import apply_algorithm
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def _std_param(runner) -> Any:
    return cast(Any, runner.alg.actor.distribution).std_param


def _std(runner) -> torch.Tensor:
    return _std_param(runner).detach().clone()


def test_the_std_is_clamped_when_bounded_and_after_every_update(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    alg = runner.alg
    alg.set_policy_std(0.5)
    with torch.no_grad():
        _std_param(runner)[0] = 0.1  # below the bound: kept
    alg.set_policy_std_max(0.2)
    std = _std(runner)
    assert float(std[0]) == pytest.approx(0.1) and torch.allclose(std[1:], torch.full_like(std[1:], 0.2))
    alg.entropy_coef = 100.0  # an entropy bonus this large pushes every std up
    fill_rollout(runner)
    alg.update()
    assert _std(runner).max() <= 0.2 + 1e-7
    alg.set_policy_std_max(None)
    fill_rollout(runner)
    alg.update()
    assert _std(runner).max() > 0.2  # unbounded again
    with pytest.raises(ValueError, match="policy_std_max"):
        alg.set_policy_std_max(0.0)


def test_the_bound_comes_from_the_config_and_from_a_stage(one_thread):
    runner = make_runner(small_cfg(num_envs=8, policy_std_max=0.3))
    assert runner.alg.policy_std_max == 0.3 and _std(runner).max() <= 0.3 + 1e-7
    apply_algorithm(runner.alg, {"policy_std_max": 0.15}, at_stage_start=False)
    assert runner.alg.policy_std_max == 0.15 and _std(runner).max() <= 0.15 + 1e-7
    with pytest.raises(ValueError, match="policy_std_max"):
        small_cfg(policy_std_max=-1.0).validate()


def test_a_loaded_or_set_std_above_the_bound_is_clamped_before_any_rollout(tmp_path, one_thread):
    a = make_runner(small_cfg(num_envs=8), log_dir=tmp_path)
    a.alg.set_policy_std(0.5)
    a.save(str(tmp_path / "model_0.pt"))
    b = make_runner(small_cfg(num_envs=8, policy_std_max=0.2))
    b.load(str(tmp_path / "model_0.pt"))
    assert _std(b).max() <= 0.2 + 1e-7  # the checkpoint's 0.5, bounded
    b.alg.set_policy_std(0.3)  # e.g. a warm start's or an init policy's std
    assert torch.allclose(_std(b), torch.full_like(_std(b), 0.2))


def test_a_log_parameterised_std_is_bounded_in_log_space(one_thread):
    from rsl_rl.modules.distribution import GaussianDistribution

    runner = make_runner(small_cfg(num_envs=8))
    dist = GaussianDistribution(12, init_std=0.5, std_type="log")
    runner.alg.actor.distribution = dist
    runner.alg.set_policy_std_max(0.2)
    assert torch.allclose(dist.log_std_param.detach().exp(), torch.full((12,), 0.2))
