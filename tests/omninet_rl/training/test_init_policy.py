"""Starting a run from an exported policy: the actor reproduces the ONNX file, the critic warm-up trains only the
value function, a foreign file is refused clearly."""

from __future__ import annotations

from pathlib import Path

import pytest
import torch

from omninet_rl.deploy.policy import PolicyError
from omninet_rl.training.start import init_from_onnx
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]

SHIPPED = Path(__file__).resolve().parents[3] / "robots" / "go2" / "policies" / "jump.onnx"


def test_import_reproduces_the_onnx_policy_and_sets_std_and_lr(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    summary = init_from_onnx(runner, SHIPPED, std=0.3, learning_rate=1e-4)
    assert summary["max_abs_error"] < 1e-4  # checked against onnxruntime inside
    assert torch.allclose(runner.alg.actor.distribution.std_param, torch.full((12,), 0.3))
    assert runner.alg.learning_rate == 1e-4
    assert all(g["lr"] == 1e-4 for g in runner.alg.optimizer.param_groups)


def test_critic_warmup_leaves_the_actor_as_loaded(one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    init_from_onnx(runner, SHIPPED, std=0.3, learning_rate=1e-4)
    runner.alg.critic_warmup_updates = 1
    actor0 = {k: v.clone() for k, v in runner.alg.actor.state_dict().items() if "normalizer" not in k}
    critic0 = {k: v.clone() for k, v in runner.alg.critic.state_dict().items() if "normalizer" not in k}
    fill_rollout(runner)
    runner.alg.update()
    for k, v in runner.alg.actor.state_dict().items():
        if k in actor0:
            assert torch.equal(v, actor0[k]), k
    assert any(not torch.equal(v, critic0[k]) for k, v in runner.alg.critic.state_dict().items() if k in critic0)
    assert runner.alg.critic_warmup_updates == 0
    fill_rollout(runner)
    runner.alg.update()  # warm-up over: the actor learns again
    assert any(not torch.equal(v, actor0[k]) for k, v in runner.alg.actor.state_dict().items() if k in actor0)


def test_foreign_files_are_refused(tmp_path, one_thread):
    runner = make_runner(small_cfg(num_envs=8))
    with pytest.raises(PolicyError, match="no such file"):
        init_from_onnx(runner, tmp_path / "missing.onnx", 0.3, 1e-4)
    bad = tmp_path / "bad.onnx"
    bad.write_bytes(b"not an onnx file")
    with pytest.raises(PolicyError, match="not a readable ONNX file"):
        init_from_onnx(runner, bad, 0.3, 1e-4)


def test_shipped_start_of_a_robot_without_its_own_policy_uses_another_robots(one_thread, capsys, monkeypatch):
    """``--init-policy shipped`` on a robot with no shipped policy of the task starts from another robot's (same
    observation and action layout; actions are offsets from each robot's own default pose), and says so."""
    from omninet_rl.cli.train import start_from_policy
    from omninet_rl.training import start

    real = start.find_shipped
    monkeypatch.setattr(start, "find_shipped", lambda robot, task: None if robot == "aliengo" else real(robot, task))
    cfg = small_cfg(num_envs=8, robot="aliengo")
    cfg.init_policy, cfg.critic_warmup_iterations = "shipped", 3
    runner = make_runner(cfg)
    summary = start_from_policy(runner, cfg)
    assert Path(summary["init_policy"]) == SHIPPED and runner.alg.critic_warmup_updates == 3
    assert "starting from go2's" in capsys.readouterr().out
