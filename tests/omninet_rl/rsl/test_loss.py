"""Eq. 4 in the update: both losses reach the estimator, weighted β and 1−β; L_reg falls when training."""

from __future__ import annotations

import pytest
import torch

from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def _grads(runner, batch, beta: float) -> dict[str, torch.Tensor]:
    alg = runner.alg
    alg.estimator_beta = beta
    alg.optimizer.zero_grad()
    loss, _ = alg.compute_loss(batch, adapt_lr=False)
    loss.backward()
    out = {}
    for name, p in list(alg.actor.named_parameters()) + [(f"critic.{n}", p) for n, p in alg.critic.named_parameters()]:
        out[name] = p.grad.detach().clone() if p.grad is not None else torch.zeros_like(p)
    return out


def _flat(grads: dict[str, torch.Tensor], prefix: str) -> torch.Tensor:
    return torch.cat([g.flatten() for k, g in grads.items() if k.startswith(prefix)])


@pytest.fixture(scope="module")
def rollout():
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    runner = make_runner(small_cfg())
    fill_rollout(runner)
    batch = next(runner.alg.storage.mini_batch_generator(1, 1))  # the whole rollout as one mini-batch
    yield runner, batch
    torch.set_num_threads(n)


def test_estimator_gets_gradient_from_both_losses(rollout, one_thread):
    runner, batch = rollout
    g0, g1, gh = (_grads(runner, batch, b) for b in (0.0, 1.0, 0.5))
    e0, e1, eh = (_flat(g, "estimator.") for g in (g0, g1, gh))
    # β=0: policy gradient only (through the undetached estimate); β=1: regression only
    assert e0.norm() > 1e-6 and e1.norm() > 1e-6
    cos = torch.dot(e0, e1) / (e0.norm() * e1.norm())
    assert cos < 0.9, f"the two gradients should be different signals, cosine {cos:.3f}"
    # the loss is linear in β, so g(0.5) is the average of g(0) and g(1)
    torch.testing.assert_close(eh, 0.5 * (e0 + e1), rtol=1e-4, atol=1e-7)
    # β=1 leaves only L_reg: the actor MLP, the std and the critic get nothing
    assert _flat(g1, "mlp.").abs().max() == 0 and _flat(g1, "critic.").abs().max() == 0
    assert _flat(g0, "critic.").norm() > 0 and _flat(g0, "mlp.").norm() > 0


def test_pure_ppo_estimator_learns_from_regression_only(one_thread):
    runner = make_runner(small_cfg(obs_variant="pure-ppo"))
    assert runner.alg.actor.mlp[0].in_features == 46
    fill_rollout(runner)
    batch = next(runner.alg.storage.mini_batch_generator(1, 1))
    assert _flat(_grads(runner, batch, 0.0), "estimator.").abs().max() == 0  # estimate does not reach the actor
    assert _flat(_grads(runner, batch, 1.0), "estimator.").norm() > 0


@pytest.mark.parametrize(("variant", "dim"), [("ours", 56), ("no-vel", 53), ("only-vel", 49)])
def test_actor_input_follows_variant(variant, dim, one_thread):
    runner = make_runner(small_cfg(num_envs=4, obs_variant=variant))
    assert runner.alg.actor.mlp[0].in_features == dim
    assert runner.alg.critic.mlp[0].in_features == 243  # eq. 3: 10 + 46 + 187


def test_regression_loss_falls_and_is_logged(one_thread):
    runner = make_runner(small_cfg(num_envs=32), seed=3)
    history = []
    for _ in range(6):
        fill_rollout(runner)
        stats = runner.alg.update()
        history.append(stats)
    assert {"estimator", "estimator_com", "estimator_feet", "estimator_vel", "surrogate", "value"} <= set(history[0])
    first, last = history[0]["estimator"], history[-1]["estimator"]
    assert last < 0.7 * first, f"L_reg {first:.4f} -> {last:.4f}"
    for h in history:
        parts = h["estimator_com"] + h["estimator_feet"] + h["estimator_vel"]
        assert abs(parts - h["estimator"]) < 1e-5 * max(1.0, h["estimator"])


def test_bf16_update_runs(one_thread):
    cfg = small_cfg(num_envs=8)
    cfg.algorithm.use_mixed_precision = True
    runner = make_runner(cfg)
    fill_rollout(runner)
    stats = runner.alg.update()
    assert all(torch.isfinite(torch.tensor(v)) for v in stats.values())


def test_beta_weights_the_two_losses_exactly(rollout, one_thread):
    """Eq. 4 as values: β=0 -> L_policy alone (surrogate + c_v value - c_e entropy), β=1 -> L_reg alone, and the
    β=0.5 loss their mean."""
    runner, batch = rollout
    alg = runner.alg
    out = {}
    for beta in (0.0, 1.0, 0.5):
        alg.estimator_beta = beta
        with torch.no_grad():
            loss, stats = alg.compute_loss(batch, adapt_lr=False)
        out[beta] = (float(loss), stats)
    s = out[0.0][1]
    policy = float(s["surrogate"]) + alg.value_loss_coef * float(s["value"]) - alg.entropy_coef * float(s["entropy"])
    assert out[0.0][0] == pytest.approx(policy, rel=1e-5, abs=1e-7)
    assert out[1.0][0] == pytest.approx(float(out[1.0][1]["estimator"]), rel=1e-6)
    assert float(out[1.0][1]["estimator"]) > 0 and abs(policy - float(out[1.0][1]["estimator"])) > 1e-3
    assert out[0.5][0] == pytest.approx(0.5 * out[0.0][0] + 0.5 * out[1.0][0], rel=1e-5)


def test_fused_optimizer_learns_the_same_update(one_thread):
    """Adam's fused kernel is a speed-up only: one update from the same rollout lands on the same weights."""
    weights = []
    for fused in (False, True):
        cfg = small_cfg(num_envs=8, fused_optimizer=fused)
        runner = make_runner(cfg, seed=4)
        assert isinstance(runner.alg.optimizer, torch.optim.Adam)
        assert runner.alg.optimizer.defaults.get("fused") is (True if fused else None)
        torch.manual_seed(5)
        fill_rollout(runner)
        runner.alg.update()
        weights.append({k: v.clone() for k, v in runner.alg.actor.state_dict().items()})
    for k in weights[0]:
        torch.testing.assert_close(weights[1][k], weights[0][k], rtol=1e-4, atol=1e-6)


def test_bf16_rollout_stores_fp32_close_to_the_fp32_rollout(one_thread):
    """``rollout_mixed_precision``: the same transition fields, fp32, within bf16 rounding of the fp32 rollout."""
    out = {}
    for bf16 in (False, True):
        runner = make_runner(small_cfg(num_envs=8, rollout_mixed_precision=bf16), seed=4)
        obs = runner.env.get_observations()
        torch.manual_seed(5)
        with torch.inference_mode():
            runner.alg.act(obs)
        t = runner.alg.transition
        out[bf16] = (t.actions, t.values, t.actions_log_prob)
    for a, b in zip(out[False], out[True]):
        assert b.dtype == torch.float32 and b.shape == a.shape
        torch.testing.assert_close(b, a, rtol=0.05, atol=0.05)
    assert not torch.equal(out[True][0], out[False][0])  # the bf16 path really ran (same noise, rounded means)
