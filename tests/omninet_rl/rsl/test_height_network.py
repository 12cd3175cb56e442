"""The base height's own network (``AlgorithmCfg.estimator_height_network``): attached as a copy it changes no
output, the policy gradient stops at its output while L_reg trains it, and checkpoints, the env-free rebuild, the
export and an ``--init-policy`` import all carry it."""

from __future__ import annotations

import io

import numpy as np
import onnxruntime as ort
import pytest
import torch

from omninet_rl.deploy.export import to_onnx_bytes, to_torchscript_bytes
from omninet_rl.rsl.runner import load_actor
from omninet_rl.training.recipe import apply_algorithm
from omninet_rl.training.start import init_from_onnx
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


def _obs(runner):
    return runner.env.get_observations()


def _height(actor) -> torch.nn.Module:
    assert actor.height_estimator is not None
    return actor.height_estimator


def test_attaching_it_changes_no_output(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    actor, obs = runner.alg.actor, _obs(runner)
    with torch.no_grad():
        before = actor.estimate(obs)
        actions = actor(obs)
    n_params = len(runner.alg.optimizer.param_groups[0]["params"])
    assert runner.alg.enable_height_network() is True
    assert runner.alg.enable_height_network() is False  # once is enough
    with torch.no_grad():  # the same numbers up to rounding (a 1-row matmul against a 10-row one)
        assert torch.allclose(actor.estimate(obs), before, atol=1e-6, rtol=0)
        assert torch.allclose(actor(obs), actions, atol=1e-6, rtol=0)
    assert len(runner.alg.optimizer.param_groups[0]["params"]) == n_params + 6  # 3 linear layers
    with pytest.raises(ValueError, match="already has"):
        actor.attach_height_network()


def test_the_policy_gradient_stops_at_the_height_output(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    runner.alg.enable_height_network()
    actor, obs = runner.alg.actor, _obs(runner)
    actor(obs).square().sum().backward()  # a loss of the actions alone: the policy's side
    assert all(p.grad is None or not p.grad.any() for p in _height(actor).parameters())
    assert any(p.grad is not None and p.grad.any() for p in actor.estimator.parameters())
    actor.zero_grad()
    actor(obs)
    assert actor.last_estimate is not None
    loss, _ = actor.estimator_loss(obs, actor.last_estimate)
    loss.backward()
    assert all(p.grad is not None and p.grad.any() for p in _height(actor).parameters())


@pytest.mark.parametrize("own_rate_first", [False, True])
def test_an_update_trains_it_in_the_estimators_group(own_rate_first, one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    alg = runner.alg
    if own_rate_first:
        alg.set_estimator_learning_rate(3e-4)
    alg.enable_height_network()
    if not own_rate_first:
        alg.set_estimator_learning_rate(3e-4)
    est_group = next(g for g in alg.optimizer.param_groups if g.get("name") == "estimator")
    assert [id(p) for p in est_group["params"]] == [id(p) for p in alg.actor.estimator_parameters()]
    before = [p.detach().clone() for p in _height(alg.actor).parameters()]
    fill_rollout(runner)
    alg.update()
    assert all(not torch.equal(p, q) for p, q in zip(_height(alg.actor).parameters(), before))
    alg.set_estimator_learning_rate(None)  # back to one group, the height network's parameters included
    assert len(alg.optimizer.param_groups) == 1
    assert {id(p) for p in _height(alg.actor).parameters()} <= {id(p) for p in alg.optimizer.param_groups[0]["params"]}


def test_checkpoints_carry_it(tmp_path, one_thread):
    cfg = small_cfg(num_envs=8)
    a = make_runner(cfg, log_dir=tmp_path)
    a.alg.set_estimator_learning_rate(3e-4)
    a.alg.enable_height_network()
    fill_rollout(a)
    a.alg.update()
    path = tmp_path / "model_0.pt"
    a.save(str(path))
    b = make_runner(small_cfg(num_envs=8))  # a resume: the runner is built without it, the load attaches it
    b.load(str(path))
    assert b.alg.actor.height_estimator is not None
    obs = _obs(a)
    with torch.no_grad():
        assert torch.equal(b.alg.actor.estimate(obs), a.alg.actor.estimate(obs))
    b.alg.set_estimator_learning_rate(3e-4)  # what the recipe's stage sets again after the load
    names = {id(p): n for n, p in a.alg.actor.named_parameters()} | {id(p): f"critic.{n}" for n, p in
                                                                      a.alg.critic.named_parameters()}
    names_b = {id(p): n for n, p in b.alg.actor.named_parameters()} | {id(p): f"critic.{n}" for n, p in
                                                                        b.alg.critic.named_parameters()}
    moments_a = {names[id(p)]: st["exp_avg"] for p, st in a.alg.optimizer.state.items()}
    moments_b = {names_b[id(p)]: st["exp_avg"] for p, st in b.alg.optimizer.state.items()}
    assert moments_a.keys() == moments_b.keys() and any(k.startswith("height_estimator.") for k in moments_a)
    for name, m in moments_a.items():  # each parameter got its own Adam moments back
        assert torch.equal(m, moments_b[name]), name
    fill_rollout(b)
    b.alg.update()
    rebuilt, meta, _ = load_actor(path)  # env-free, from the metadata
    assert meta["actor_cfg"]["height_network"] is True and rebuilt.height_estimator is not None
    deploy = rebuilt.as_deploy()
    hist = obs["history"][:4]
    with torch.no_grad():
        torch_est = deploy(obs["policy"][:4], hist)[1].numpy()
        assert np.allclose(torch_est, a.alg.actor.estimate(obs)[:4].numpy(), atol=1e-5)
    sess = ort.InferenceSession(to_onnx_bytes(deploy), providers=["CPUExecutionProvider"])
    onnx_est = sess.run(["estimates"], {"policy": obs["policy"][:4].numpy(), "history": hist.numpy()})[0]
    assert np.allclose(np.asarray(onnx_est), torch_est, atol=1e-5)


@pytest.mark.parametrize("trained", [False, True])
def test_an_export_with_it_starts_a_run(trained, tmp_path, one_thread):
    """Also right after the attach, when the height network's hidden layers equal the estimator's (the ONNX
    optimiser then keeps one copy of each identical tensor)."""
    a = make_runner(small_cfg(num_envs=8))
    a.alg.enable_height_network()
    if trained:
        with torch.no_grad():
            for p in _height(a.alg.actor).parameters():
                p.add_(0.01)
    onnx = tmp_path / "policy.onnx"
    onnx.write_bytes(to_onnx_bytes(a.alg.actor.as_deploy()))
    b = make_runner(small_cfg(num_envs=8))
    summary = init_from_onnx(b, onnx, std=0.3, learning_rate=1e-4)
    assert summary["max_abs_error"] < 1e-4 and b.alg.actor.height_estimator is not None
    obs = _obs(a)
    with torch.no_grad():
        assert torch.allclose(b.alg.actor.estimate(obs), a.alg.actor.estimate(obs), atol=1e-6)
    ts = torch.jit.load(io.BytesIO(to_torchscript_bytes(b.alg.actor.as_deploy())))
    with torch.no_grad():
        assert torch.allclose(ts(obs["policy"], obs["history"])[1], a.alg.actor.estimate(obs), atol=1e-5)


def test_the_config_flag_attaches_it_after_a_load(tmp_path, one_thread):
    """``estimator_height_network`` set in the config: the network is attached at the first rollout step, after a
    checkpoint without one (or an export) is loaded, as a copy of the loaded estimator."""
    a = make_runner(small_cfg(num_envs=8), log_dir=tmp_path)
    fill_rollout(a)
    a.alg.update()
    a.save(str(tmp_path / "model_0.pt"))
    b = make_runner(small_cfg(num_envs=8, estimator_height_network=True))
    assert b.alg.actor.height_estimator is None and b.alg.height_network_pending
    b.load(str(tmp_path / "model_0.pt"))
    obs = _obs(b)
    with torch.no_grad():
        before = b.alg.actor.estimate(obs)
    fill_rollout(b)
    assert b.alg.actor.height_estimator is not None and not b.alg.height_network_pending
    with torch.no_grad():
        assert torch.allclose(b.alg.actor.estimate(obs), before, atol=1e-6)
    b.alg.update()


def test_a_stage_attaches_it_and_cannot_take_it_away(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    apply_algorithm(runner.alg, {"estimator_height_network": False}, at_stage_start=True)
    assert runner.alg.actor.height_estimator is None
    apply_algorithm(runner.alg, {"estimator_height_network": True}, at_stage_start=True)
    assert runner.alg.actor.height_estimator is not None
    with pytest.raises(ValueError, match="stays"):
        apply_algorithm(runner.alg, {"estimator_height_network": False}, at_stage_start=True)
