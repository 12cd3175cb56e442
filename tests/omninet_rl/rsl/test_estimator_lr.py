"""The estimator's own learning rate: a second Adam group that keeps its moments, a fixed rate the KL schedule
leaves alone, and checkpoints that resume with or without it."""

from __future__ import annotations

import pytest
import torch

from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def _groups(runner) -> list[tuple[str | None, int, float]]:
    return [(g.get("name"), len(g["params"]), g["lr"]) for g in runner.alg.optimizer.param_groups]


def test_the_estimator_gets_its_own_fixed_rate_and_keeps_its_moments(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    alg = runner.alg
    fill_rollout(runner)
    alg.update()
    n_est = len(list(alg.actor.estimator.parameters()))
    n_all = len(alg.optimizer.param_groups[0]["params"])
    moments = {id(p): alg.optimizer.state[p]["exp_avg"].clone() for p in alg.actor.estimator.parameters()}
    alg.set_estimator_learning_rate(3e-4)
    assert _groups(runner) == [(None, n_all - n_est, alg.learning_rate), ("estimator", n_est, 3e-4)]
    for p in alg.actor.estimator.parameters():
        assert torch.equal(alg.optimizer.state[p]["exp_avg"], moments[id(p)])
    alg.desired_kl = 1e-9  # every update's KL is far above: the shared rate falls, the estimator's stays
    alg.set_learning_rate(1e-3)
    before = alg.learning_rate
    fill_rollout(runner)
    alg.update()
    assert alg.learning_rate < before and alg.optimizer.param_groups[1]["lr"] == 3e-4
    alg.set_learning_rate(5e-4)
    assert _groups(runner)[1][2] == 3e-4 and _groups(runner)[0][2] == 5e-4
    alg.set_estimator_learning_rate(None)
    assert _groups(runner) == [(None, n_all, 5e-4)]
    with pytest.raises(ValueError, match="estimator_learning_rate"):
        alg.set_estimator_learning_rate(0.0)


@pytest.mark.parametrize("saved_own, loading_own", [(True, False), (False, True), (True, True)])
def test_checkpoints_resume_across_the_estimator_rate_setting(saved_own, loading_own, tmp_path, one_thread):
    cfg = small_cfg(num_envs=8)
    cfg.algorithm.estimator_learning_rate = 2e-4 if saved_own else None
    a = make_runner(cfg, log_dir=tmp_path)
    fill_rollout(a)
    a.alg.update()
    a.save(str(tmp_path / "model_0.pt"))
    cfg_b = small_cfg(num_envs=8)
    cfg_b.algorithm.estimator_learning_rate = 7e-4 if loading_own else None
    b = make_runner(cfg_b)
    b.load(str(tmp_path / "model_0.pt"))
    est = [g for g in b.alg.optimizer.param_groups if g.get("name") == "estimator"]
    if loading_own and not saved_own:
        assert est and est[0]["lr"] == 7e-4  # the run's setting, the saved moments
    elif saved_own:
        assert est and est[0]["lr"] == 2e-4  # the saved group and its rate
    p = next(iter(b.alg.actor.estimator.parameters()))
    q = next(iter(a.alg.actor.estimator.parameters()))
    assert torch.equal(b.alg.optimizer.state[p]["exp_avg"], a.alg.optimizer.state[q]["exp_avg"])
    fill_rollout(b)
    b.alg.update()
