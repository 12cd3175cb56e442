"""Export: ONNX (onnxruntime) and TorchScript agree with the torch actor; self-contained; JSON complete."""

from __future__ import annotations

import json
import warnings

import numpy as np
import onnx
import onnxruntime as ort
import pytest
import torch
from tensordict import TensorDict

from omninet_rl.cli import export as export_mod
from tests.omninet_rl.helpers import fill_rollout, make_runner, one_thread, small_cfg

__all__ = ["one_thread"]


@pytest.fixture(scope="module", params=["ours", "pure-ppo"])
def exported(request, tmp_path_factory):
    """A runner after one update (non-trivial normalisers), saved once: the save exports."""
    n = torch.get_num_threads()
    torch.set_num_threads(1)
    runner = make_runner(small_cfg(num_envs=16, obs_variant=request.param), export_on_save=True)
    fill_rollout(runner)
    runner.alg.update()
    run = tmp_path_factory.mktemp(f"run-{request.param}")
    runner.save(str(run / "model_0.pt"))
    yield runner, run
    torch.set_num_threads(n)


def _reference(runner, policy: torch.Tensor, history: torch.Tensor) -> tuple[np.ndarray, np.ndarray]:
    """What the live training actor computes (deterministic mean) for the same inputs."""
    actor = runner.alg.actor
    actor.eval()
    b = policy.shape[0]
    obs = TensorDict({"policy": policy, "history": history, "estimator_target": torch.zeros(b, 10),
                      "height_scan": torch.zeros(b, 187)}, batch_size=[b])
    with torch.inference_mode():
        actions = actor(obs)
        est = actor.last_estimate
    actor.train()
    return actions.numpy(), est.numpy()


@pytest.mark.parametrize("batch", [1, 7])
def test_onnx_and_torchscript_match_torch(exported, batch):
    runner, run = exported
    g = torch.Generator().manual_seed(batch)
    policy, history = torch.randn(batch, 46, generator=g), torch.randn(batch, 920, generator=g)
    ref_a, ref_e = _reference(runner, policy, history)
    sess = ort.InferenceSession(str(run / "exported" / "policy.onnx"))
    onnx_a, onnx_e = sess.run(["actions", "estimates"], {"policy": policy.numpy(), "history": history.numpy()})
    np.testing.assert_allclose(onnx_a, ref_a, atol=1e-5, rtol=0)
    np.testing.assert_allclose(onnx_e, ref_e, atol=1e-5, rtol=0)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ts = torch.jit.load(str(run / "exported" / "policy.pt"))
    ts_a, ts_e = ts(policy, history)
    np.testing.assert_allclose(ts_a.detach().numpy(), ref_a, atol=1e-5, rtol=0)
    np.testing.assert_allclose(ts_e.detach().numpy(), ref_e, atol=1e-5, rtol=0)
    assert ref_a.shape == (batch, 12) and ref_e.shape == (batch, 10)


def test_onnx_is_one_file_with_dynamic_batch(exported):
    _, run = exported
    files = sorted(p.name for p in (run / "exported").iterdir())
    assert files == ["policy.json", "policy.onnx", "policy.pt"]  # no policy.onnx.data
    model = onnx.load(str(run / "exported" / "policy.onnx"))
    onnx.checker.check_model(model)
    assert any(o.domain in ("", "ai.onnx") and o.version == 18 for o in model.opset_import)
    for value in list(model.graph.input) + list(model.graph.output):
        dim0 = value.type.tensor_type.shape.dim[0]
        assert dim0.dim_param and not dim0.dim_value, f"{value.name} has a fixed batch"
    assert [i.name for i in model.graph.input] == ["policy", "history"]
    assert [o.name for o in model.graph.output] == ["actions", "estimates"]


def test_deployment_json(exported):
    runner, run = exported
    info = json.loads((run / "exported" / "policy.json").read_text())
    for key in ("robot", "task", "joint_names", "default_joint_pos", "kp", "kd", "motor", "action_scale", "control_dt",
                "policy_obs_layout", "policy_obs_clip", "history_length", "history_reset", "estimate_layout"):
        assert key in info, key
    assert info["kp"] == 40.0 and info["kd"] == 1.2 and info["motor"]["model"] == "unitree"
    net = info["network"]
    assert net["inputs"] == {"policy": [-1, 46], "history": [-1, 920]}
    assert net["outputs"] == {"actions": [-1, 12], "estimates": [-1, 10]}
    assert net["checkpoint"] == "model_0.pt" and net["onnx_opset"] == 18 and net["height_network"] is False
    variant = runner.train_cfg.obs_variant
    assert net["obs_variant"] == variant
    assert net["actor_input"][-1] == "policy" and len(net["actor_input"]) == (11 if variant == "ours" else 1)


def test_export_command_works_from_checkpoint_alone(exported, tmp_path, capsys):
    _, run = exported
    assert export_mod.main([str(run / "model_0.pt"), "--out", str(tmp_path / "cli")]) == 0
    assert "policy.onnx" in capsys.readouterr().out
    a = ort.InferenceSession(str(tmp_path / "cli" / "policy.onnx"))
    b = ort.InferenceSession(str(run / "exported" / "policy.onnx"))
    feed = {"policy": np.ones((3, 46), np.float32), "history": np.ones((3, 920), np.float32)}
    for x, y in zip(a.run(None, feed), b.run(None, feed)):
        np.testing.assert_array_equal(x, y)


def test_export_command_reports_bad_checkpoint(tmp_path, capsys):
    bad = tmp_path / "model_1.pt"
    bad.write_bytes(b"junk")
    with pytest.raises(SystemExit) as err:
        export_mod.main([str(bad)])
    assert err.value.code == 2 and "corrupt" in capsys.readouterr().err


def test_rsl_rl_export_hooks_write_the_same_models(exported, tmp_path):
    runner, run = exported
    runner.export_policy_to_onnx(str(tmp_path))
    runner.export_policy_to_jit(str(tmp_path))
    feed = {"policy": np.full((2, 46), 0.5, np.float32), "history": np.full((2, 920), -0.5, np.float32)}
    a = ort.InferenceSession(str(tmp_path / "policy.onnx")).run(None, feed)
    b = ort.InferenceSession(str(run / "exported" / "policy.onnx")).run(None, feed)
    for x, y in zip(a, b):
        np.testing.assert_allclose(x, y, atol=1e-6)
    assert (tmp_path / "policy.pt").is_file() and not (tmp_path / "policy.onnx.data").exists()
