"""play.py: the rerun file of a zero-agent run, clear errors for bad input, scripts, controller, eval, video."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import torch

import omninet_rl.deploy.policy as policy_mod
from omninet_gym import make_env
from tests.omninet_rl.play_helpers import rrd_entities, rrd_verify, write_random_onnx

ROOT = Path(__file__).resolve().parents[3]
sys.path.insert(0, str(ROOT))
import play  # noqa: E402


def run_play(*args: str, timeout: float = 120) -> subprocess.CompletedProcess:
    env = {**os.environ, "PYTHONWARNINGS": "ignore::DeprecationWarning"}
    return subprocess.run([sys.executable, str(ROOT / "play.py"), *args], capture_output=True, text=True,
                          timeout=timeout, cwd=ROOT, env=env)


@pytest.fixture(scope="module")
def deploy_info():
    env = make_env("jump", "go2", play=True, num_envs=1)
    info = env.deployment_info()
    env.close()
    return info


def tiny_policy(folder: Path, name: str, info: dict, seed: int = 0, **changes) -> Path:
    return write_random_onnx(folder / f"{name}.onnx", seed=seed, info={**info, **changes})


def test_zero_agent_writes_a_verified_rrd_with_all_entities(tmp_path):
    """The issue's check: ``play.py --agent zero --rerun save x.rrd --steps 200``."""
    out = tmp_path / "x.rrd"
    res = run_play("--agent", "zero", "--rerun", "save", str(out), "--steps", "200")
    assert res.returncode == 0, res.stderr
    assert "jumps: 0" in res.stdout and "Max Height [m]" in res.stdout  # the metrics table is printed
    ver = rrd_verify(out)
    assert ver.returncode == 0 and "verified without error" in ver.stdout + ver.stderr
    ents = rrd_entities(out)
    for e in ("/world/env0/base/trunk", "/world/env0/FL_foot/FL_foot", "/world/env0/trails/feet",
              "/plots/height/real", "/plots/height/command", "/plots/angles/FL", "/plots/torques/RR",
              "/timeline/phase", "/timeline/controller", "/status", "/events"):
        assert e in ents, e


def test_trained_without_a_policy_fails_clearly(monkeypatch, tmp_path, capsys):
    monkeypatch.setattr(policy_mod, "policies_dir", lambda robot: tmp_path / robot / "policies")
    assert play.main(["--steps", "5"]) == 2
    err = capsys.readouterr().err
    assert "no trained jump policy for go2" in err and "--agent zero" in err and "--checkpoint" in err


def test_shipped_policy_is_picked_up(monkeypatch, tmp_path, deploy_info, capsys):
    shipped = tmp_path / "go2" / "policies"
    shipped.mkdir(parents=True)
    tiny_policy(shipped, "jump_go2", deploy_info)
    monkeypatch.setattr(policy_mod, "policies_dir", lambda robot: tmp_path / robot / "policies")
    assert play.main(["--steps", "5"]) == 0
    assert "policies/jump_go2.onnx" in capsys.readouterr().out


def test_bad_policies_and_checkpoints(tmp_path, deploy_info, capsys):
    foreign = tiny_policy(tmp_path, "aliengo", deploy_info, robot="aliengo")
    assert play.main(["--policy", str(foreign), "--steps", "5"]) == 2
    assert "exported for robot 'aliengo'" in capsys.readouterr().err
    assert play.main(["--checkpoint", str(tmp_path / "missing.pt"), "--steps", "5"]) == 2
    assert "does not exist" in capsys.readouterr().err
    garbage = tmp_path / "model_1.pt"
    garbage.write_bytes(b"not a checkpoint")
    assert play.main(["--checkpoint", str(garbage), "--steps", "5"]) == 2
    assert "is corrupt" in capsys.readouterr().err
    (tmp_path / "lone").mkdir()
    lone = write_random_onnx(tmp_path / "lone" / "p.onnx")
    assert play.main(["--policy", str(lone), "--steps", "5"]) == 2
    assert "no deployment JSON" in capsys.readouterr().err
    assert play.main(["--checkpoint", "latest", "--log-root", str(tmp_path), "--steps", "5"]) == 2
    assert "no checkpoint" in capsys.readouterr().err


def test_argument_errors(capsys):
    assert play.main(["--agent", "zero", "--rerun", "save"]) == 2
    assert "needs exactly one file name" in capsys.readouterr().err
    assert play.main(["--agent", "zero", "--rerun", "serve", "x.rrd"]) == 2
    assert play.main(["--agent", "zero", "--script", "--vx", "1"]) == 2
    assert "not both" in capsys.readouterr().err
    assert play.main(["--agent", "zero", "--script", "nope"]) == 2
    assert "unknown script" in capsys.readouterr().err


def test_out_of_range_commands_run_with_an_extrapolation_warning(capsys):
    assert play.main(["--agent", "zero", "--yaw-rate", "3.0", "--height", "0.9", "--steps", "5"]) == 0
    err = capsys.readouterr().err
    assert "yaw_rate=3 is outside the trained range" in err and "extrapolation" in err and "height=0.9" in err


def test_scripts():
    demo = play.load_script("demo")
    labels = [s.label for s in demo]
    assert {"stand", "forward jump", "side jump", "270 deg yaw jump"} <= set(labels)
    src = play.CommandSource(script=demo, dt=0.02)
    assert src.num_steps == round(sum(s.duration_s for s in demo) / 0.02)
    assert src.at(0)[1] == "stand" and src.at(60)[1] == "forward jump"
    assert src.at(10**6)[1] == demo[-1].label  # holds the last segment
    yaw = next(s for s in demo if s.label.startswith("270"))
    assert yaw.yaw_rate * 0.8 == pytest.approx(np.deg2rad(270), rel=0.01)


def test_script_file_and_multi_env(tmp_path, capsys):
    f = tmp_path / "s.json"
    f.write_text(json.dumps([{"label": "stand", "duration_s": 0.1}, {"label": "hop", "duration_s": 0.1,
                                                                      "height": 0.5}]))
    assert play.main(["--agent", "random", "--script", str(f), "--num-envs", "3"]) == 0
    out = capsys.readouterr().out
    assert "3 env(s) | 10 steps" in out


def test_controller_with_exported_jump_and_trot_policies(tmp_path, deploy_info, capsys):
    jump = tiny_policy(tmp_path, "jump", deploy_info, seed=1)
    trot = tiny_policy(tmp_path, "trot", {**deploy_info, "task": "trot"}, seed=2)
    rrd = tmp_path / "c.rrd"
    rc = play.main(["--policy", str(jump), "--controller", "--trot-policy", str(trot), "--script", "walk-jump",
                    "--steps", "40", "--rerun", "save", str(rrd)])
    assert rc == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "controller:" in out and "jump->stand switches" in out
    assert rrd.stat().st_size > 0


def test_eval_flag_writes_eval_json(tmp_path, capsys):
    out = tmp_path / "ev"
    rc = play.main(["--agent", "zero", "--eval", "--trials", "1", "--duration", "0.2", "--commands", "up-0.66",
                    "--no-plots", "--out", str(out)])
    assert rc == 0, capsys.readouterr().err
    report = json.loads((out / "eval.json").read_text())
    assert report["commands"][0]["name"] == "up-0.66"


def test_video_or_a_clear_message(tmp_path):
    out = tmp_path / "v.gif"
    res = run_play("--agent", "zero", "--steps", "6", "--video", str(out))
    if res.returncode == 0:
        assert out.stat().st_size > 1000
    else:
        assert "offscreen rendering is unavailable" in res.stderr, res.stderr


def test_onnx_with_the_right_names_but_wrong_shapes_is_refused(tmp_path, deploy_info):
    """Refused when loaded, naming the input, instead of crashing inside onnxruntime at the first step."""
    import warnings

    from omninet_rl.deploy.policy import PolicyError, load_onnx

    class Wrong(torch.nn.Module):
        def forward(self, policy, history):
            return policy[:, :12] * 0, history[:, :10] * 0

    path = tmp_path / "wrong.onnx"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        torch.onnx.export(Wrong(), (torch.zeros(2, 40), torch.zeros(2, 800)), str(path),
                          input_names=["policy", "history"], output_names=["actions", "estimates"],
                          dynamic_axes={k: {0: "b"} for k in ("policy", "history", "actions", "estimates")},
                          opset_version=17, dynamo=False)
    path.with_suffix(".json").write_text(__import__("json").dumps(deploy_info))
    with pytest.raises(PolicyError, match=r"policy has shape \['b', 40\]"):
        load_onnx(path)


def test_rerun_spawn_without_a_display_fails_fast(monkeypatch):
    import play

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(play.sys, "platform", "linux")
    with pytest.raises(ValueError, match="no display"):
        play.parse_rerun(["spawn"])
    assert play.parse_rerun(["serve"]) == ("serve", None)


def test_play_and_evaluate_share_one_rollout_and_record_the_same_trace(tmp_path, monkeypatch):
    """play.py with a script "stand 0.6 s, then jump 0.5 m for 1 s" and the evaluation of that command (1 trial,
    no randomisation, the same seed) run the same loop and record identical traces."""
    import json

    import omninet_rl.cli.play as play_mod
    import omninet_rl.evaluation as ev_mod
    import omninet_rl.evaluation.rollout as ro
    import omninet_rl.evaluation.trials as trials_mod

    traces = []
    real = ro.rollout

    def spy(env, loop, command_at, steps, trace, **kw):
        out = real(env, loop, command_at, steps, trace, **kw)
        traces.append(trace.arrays)
        return out

    monkeypatch.setattr(ro, "rollout", spy)
    monkeypatch.setattr(trials_mod, "rollout", spy)
    monkeypatch.setattr(play_mod, "rollout", spy)
    script = tmp_path / "s.json"
    script.write_text(json.dumps([{"label": "stand", "duration_s": 0.6},
                                  {"label": "jump", "duration_s": 1.0, "height": 0.5}]))
    assert play.main(["--agent", "random", "--script", str(script), "--seed", "10000", "--steps", "80"]) == 0
    cfg = ev_mod.EvalCfg(trials=1, duration_s=1.0, settle_s=0.6, seed=10000, randomize=False, plots=False)
    from omninet_rl.deploy.policy import load_agent

    agent = load_agent("random", seed=10000)  # what play.py builds for --agent random --seed 10000
    ev_mod.evaluate(agent, "jump", "go2", [ev_mod.EvalCommand("j", height=0.5)], cfg, None)
    assert len(traces) == 2
    a, b = traces
    for k in ("base_height", "q", "tau", "command", "user_command", "phase"):
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_trot_runs_report_velocity_tracking(capsys):
    assert play.main(["--task", "trot", "--agent", "zero", "--steps", "80", "--vx", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "velocity tracking" in out and "v_x commanded +0.50" in out


def test_device_flag_on_play_and_evaluate(capsys):
    import torch as _torch

    import omninet_rl.evaluate as ev_mod

    assert play.main(["--agent", "zero", "--steps", "3", "--device", "cpu:0"]) == 0
    if not _torch.cuda.is_available():
        assert play.main(["--agent", "zero", "--steps", "3", "--device", "cuda"]) == 2
        assert "CUDA is not available" in capsys.readouterr().err
        assert ev_mod.main(["--agent", "zero", "--trials", "1", "--duration", "0.1", "--no-plots", "--device", "cuda",
                            "--commands", "up-0.52"]) == 2
        assert "CUDA is not available" in capsys.readouterr().err
