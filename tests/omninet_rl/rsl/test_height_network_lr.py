"""The base height network's own learning rate (``AlgorithmCfg.height_network_learning_rate``): a group of its own
at a fixed rate, set before or after the network is attached, beside or without the estimator's own group, and
checkpoints that resume across every combination of the two settings."""

from __future__ import annotations

import pytest
import torch

from omninet_rl.training.recipe import apply_algorithm
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def _groups(alg) -> dict[str | None, tuple[int, float]]:
    return {g.get("name"): (len(g["params"]), g["lr"]) for g in alg.optimizer.param_groups}


def _height(alg) -> torch.nn.Module:
    assert alg.actor.height_estimator is not None
    return alg.actor.height_estimator


def _all_params_once(alg) -> None:
    ids = [id(p) for g in alg.optimizer.param_groups for p in g["params"]]
    model = [id(p) for p in (*alg.actor.parameters(), *alg.critic.parameters())]
    assert len(ids) == len(set(ids)) and set(ids) == set(model)


@pytest.mark.parametrize("rate_first", [True, False])
@pytest.mark.parametrize("estimator_rate", [None, 2e-4])
def test_the_height_network_gets_its_own_fixed_rate(rate_first, estimator_rate, one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    alg = runner.alg
    if estimator_rate is not None:
        alg.set_estimator_learning_rate(estimator_rate)
    steps = [lambda: alg.set_height_network_learning_rate(3e-4), alg.enable_height_network]
    for step in steps if rate_first else steps[::-1]:
        step()
    groups = _groups(alg)
    assert groups["height_estimator"] == (6, 3e-4)  # 3 linear layers
    if estimator_rate is not None:
        assert groups["estimator"] == (len(list(alg.actor.estimator.parameters())), estimator_rate)
    _all_params_once(alg)
    fill_rollout(runner)
    before = [p.detach().clone() for p in _height(alg).parameters()]
    alg.desired_kl = 1e-9  # the KL schedule lowers the shared rate and leaves the height network's
    alg.update()
    assert _groups(alg)["height_estimator"][1] == 3e-4 and alg.learning_rate < 1e-3
    assert any(not torch.equal(a, b) for a, b in zip(before, _height(alg).parameters()))
    alg.set_height_network_learning_rate(None)  # back into the estimator's group (or the shared one)
    assert "height_estimator" not in _groups(alg)
    _all_params_once(alg)
    alg.set_estimator_learning_rate(None)
    assert list(_groups(alg)) == [None]
    _all_params_once(alg)
    with pytest.raises(ValueError, match="height_network_learning_rate"):
        alg.set_height_network_learning_rate(1.5)


@pytest.mark.parametrize("saved", [(None, None), (3e-4, None), (3e-4, 2e-4), (None, 2e-4)])
@pytest.mark.parametrize("loading", [(None, None), (5e-4, None), (5e-4, 7e-4), (None, 7e-4)])
def test_checkpoints_resume_across_both_rate_settings(saved, loading, tmp_path, one_thread):
    cfg = small_cfg(num_envs=8)
    cfg.algorithm.height_network_learning_rate, cfg.algorithm.estimator_learning_rate = saved
    cfg.algorithm.estimator_height_network = True
    a = make_runner(cfg, log_dir=tmp_path)
    fill_rollout(a)  # the first rollout step attaches the network
    a.alg.update()
    a.save(str(tmp_path / "model_0.pt"))
    cfg_b = small_cfg(num_envs=8)
    cfg_b.algorithm.height_network_learning_rate, cfg_b.algorithm.estimator_learning_rate = loading
    b = make_runner(cfg_b)
    b.load(str(tmp_path / "model_0.pt"))
    groups = _groups(b.alg)
    for name, was, now in (("height_estimator", saved[0], loading[0]), ("estimator", saved[1], loading[1])):
        if was is None and now is None:
            assert name not in groups
        else:  # the saved group and its rate where the checkpoint has one, else the run's setting
            assert groups[name][1] == (was if was is not None else now)
    _all_params_once(b.alg)
    for p, q in zip(_height(b.alg).parameters(), _height(a.alg).parameters()):
        assert torch.equal(b.alg.optimizer.state[p]["exp_avg"], a.alg.optimizer.state[q]["exp_avg"])
    fill_rollout(b)
    b.alg.update()


def test_a_stage_sets_it(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    apply_algorithm(runner.alg, {"estimator_height_network": True, "height_network_learning_rate": 3e-4}, True)
    assert _groups(runner.alg)["height_estimator"][1] == 3e-4
    apply_algorithm(runner.alg, {"height_network_learning_rate": 1e-4}, False)
    assert _groups(runner.alg)["height_estimator"][1] == 1e-4
