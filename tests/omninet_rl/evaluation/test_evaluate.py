"""Evaluation: jump segmentation and metric definitions on synthetic traces, eval.json/eval.md/PNGs end to end."""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math

import numpy as np
import pytest

from omninet_rl import evaluation as ev
from omninet_rl.deploy.policy import ZeroAgent
from tests.omninet_rl.play_helpers import HopAgent

DT = 0.02


def synthetic_trace(yaw_total_deg: float = 270.0) -> dict[str, np.ndarray]:
    """One robot: stand (0-9), take-off (10-12), flight (13-32), touch-down at 33, landing, stand."""
    t = 50
    tr: dict[str, np.ndarray] = {
        "contact": np.ones((t, 4), bool),
        "phase": np.zeros(t, int),
        "touchdown": np.zeros(t, bool),
        "success": np.zeros(t, bool),
        "apex": np.full(t, 0.34),
        "base_height": np.full(t, 0.32),
        "base_xy": np.zeros((t, 2)),
        "yaw": np.zeros(t),
        "speed": np.full(t, 0.1),
        "feet_z_body": np.full(t, -0.3),
        "tau": np.ones((t, 12)),
        "qd": np.zeros((t, 12)),
        "at_limit": np.zeros((t, 12), dtype=bool),
        "command": np.tile([1.0, 0.0, 0.0, 0.6], (t, 1)),
        "est": np.zeros((t, 10)),
        "target": np.zeros((t, 10)),
    }
    tr["phase"][10:13] = 1  # take-off
    tr["contact"][13:33] = False  # 20 steps in the air
    tr["phase"][13:23], tr["phase"][23:33] = 2, 3
    tr["phase"][33:43] = 4
    tr["touchdown"][33] = tr["success"][33] = True
    tr["apex"][33] = 0.61
    tr["base_height"][13:33] = 0.32 + 0.29 * np.sin(np.linspace(0, np.pi, 20))
    # heading 90 deg at lift-off (step 12): a world +y displacement is "forward"
    yaw = np.full(t, np.pi / 2)
    turn = np.deg2rad(yaw_total_deg) * np.clip((np.arange(t) - 12) / 21, 0, 1)
    tr["yaw"] = (yaw + turn + np.pi) % (2 * np.pi) - np.pi  # wrapped, as the env reports it
    tr["base_xy"][13:] = [[0.1, 0.8]]
    tr["speed"][11] = 3.0  # peak during take-off
    tr["speed"][40] = 2.5  # inside the landing window
    tr["speed"][48] = 9.0  # after the window: not counted
    tr["feet_z_body"][20] = -0.05  # maximum tuck
    tr["tau"][38, 2] = 40.0  # landing peak on FL calf
    tr["tau"][47, 1] = 99.0  # after the window
    tr["qd"][12, 2] = -14.0  # take-off: FL calf extends fast
    tr["qd"][47, 2] = 30.0  # after the window: not counted
    tr["at_limit"][10:13, 2] = True  # FL calf on its motor limit for the 3 take-off steps of a 34-step window
    return tr


def test_find_jumps_metric_definitions():
    tr = synthetic_trace()
    (j,) = ev.find_jumps(tr, 0, DT, body_length=0.7, leg_length=0.4, landing_window_s=0.2)
    assert (j.takeoff_start, j.liftoff, j.touchdown, j.window_end) == (10, 12, 33, 43)
    assert j.success and j.apex_height == pytest.approx(tr["base_height"].max())
    assert j.aerial_time == pytest.approx(20 * DT)
    assert j.max_base_speed == pytest.approx(3.0)
    assert j.min_feet_height_body == pytest.approx(-0.05)  # max tuck, docs/notes/sources.md §S8
    assert j.forward_distance == pytest.approx(0.8) and j.lateral_distance == pytest.approx(-0.1)
    assert j.jump_length == pytest.approx(math.hypot(0.1, 0.8))
    assert j.jump_length_over_body == pytest.approx(j.jump_length / 0.7)
    assert j.jump_length_over_leg == pytest.approx(j.jump_length / 0.4)
    assert j.yaw_per_jump_deg == pytest.approx(270.0, abs=1e-6)  # unwrapped through +-180
    assert math.isnan(j.cycle_forward_distance)  # the only jump: no next lift-off
    assert j.peak_torque[2] == pytest.approx(40.0) and j.peak_torque[1] == pytest.approx(1.0)
    assert j.peak_joint_speed[2] == pytest.approx(14.0) and j.peak_joint_speed[5] == 0.0
    assert j.motor_limit_share[2] == pytest.approx(3 / 34) and j.motor_limit_share[1] == 0.0


def test_find_jumps_skips_settling_and_sags():
    tr = synthetic_trace()
    assert ev.find_jumps(tr, 0, DT, 0.7, 0.4, start_step=20) == []  # lift-off during settling
    sag = synthetic_trace()
    sag["base_height"][13:33] = 0.30  # all feet off but the base does not rise: not a jump
    assert ev.find_jumps(sag, 0, DT, 0.7, 0.4) == []


def test_trial_metrics_and_summary():
    tr = synthetic_trace()
    tr["est"][:, 0] = tr["target"][:, 0] + 0.01
    jumps = ev.find_jumps(tr, 0, DT, 0.7, 0.4)
    limits = np.array([23.7, 23.7, 45.43] * 4)
    m = ev.trial_metrics(tr, jumps, limits)
    assert set(m) == set(ev.ALL_METRICS)
    assert m["success_rate"] == 1.0 and m["first_jump_success"] == 1.0
    assert m["first_jump_apex"] == pytest.approx(jumps[0].apex_height)
    missed = dataclasses.replace(jumps[0], success=False, apex_height=jumps[0].apex_height - 0.1)
    for order, first in (([missed, jumps[0]], 0.0), ([jumps[0], missed], 1.0)):  # the first jump, not the mean
        mm = ev.trial_metrics(tr, order, limits)
        assert mm["success_rate"] == 0.5 and mm["first_jump_success"] == first
        assert mm["first_jump_apex"] == pytest.approx(order[0].apex_height)
    assert m["peak_torque_calf"] == pytest.approx(40.0)
    assert m["peak_torque_ratio_calf"] == pytest.approx(40.0 / 45.43)
    assert m["peak_joint_speed_calf"] == pytest.approx(14.0)
    assert m["motor_limit_share_calf"] == pytest.approx(3 / 34 / 4)  # one of four calves
    assert m["estimator_rmse_height"] == pytest.approx(0.01)
    assert m["estimator_rmse_height_flight"] == pytest.approx(0.01)
    j = jumps[0]
    assert (j.liftoff, j.touchdown) == (12, 33)  # synthetic_trace: feet off at steps 13-32
    tr["est"][13:33, 0] += 0.02  # the estimate worse in flight only
    m2 = ev.trial_metrics(tr, jumps, limits)
    assert m2["estimator_rmse_height_flight"] == pytest.approx(0.03)
    assert 0.01 < m2["estimator_rmse_height"] < 0.03
    tr["est"][[12, 33], 0] += 1.0  # lift-off and touch-down steps are stance: not in the flight RMSE
    assert ev.trial_metrics(tr, jumps, limits)["estimator_rmse_height_flight"] == pytest.approx(0.03)
    none = ev.trial_metrics(tr, [], limits)
    assert none["success_rate"] == 0.0 and math.isnan(none["apex_height"])
    s = ev.summarize([m, {**m, "apex_height": m["apex_height"] + 0.02}, none])
    assert s["apex_height"]["n"] == 2 and s["success_rate"]["n"] == 3
    assert s["apex_height"]["std"] == pytest.approx(np.std([0, 0.02], ddof=1))
    assert ev.summarize([none])["apex_height"] == {"mean": None, "std": None, "n": 0}


def test_command_checker_warns_extrapolation_once():
    c = ev.CommandChecker(np.array([[-0.2, 1.0], [-0.5, 0.5], [-0.8, 0.8], [0.32, 0.7]]), 0.38, 0.32)
    assert c.outside(np.array([0.5, 0.0, 0.0, 0.66])) == []
    assert c.outside(np.array([0.0, 0.0, 0.0, 0.32])) == []  # the stand command is always in range
    with pytest.warns(UserWarning, match="extrapolation"):
        msgs = c.check(np.array([0.0, 0.0, 3.0, 0.8]))
    assert len(msgs) == 2 and "yaw_rate=3" in msgs[0] and "height=0.8" in msgs[1]
    assert c.check(np.array([0.0, 0.0, 4.0, 0.9]), warn=False) == []  # once per column


def test_eval_env_cfg_never_clips_and_keeps_defaults():
    from omninet_gym import make_cfg

    cfg = ev.eval_env_cfg("jump", "go2", randomize=True)
    assert cfg.commands.yaw_rate[1] >= 10 and cfg.randomization.payload
    assert make_cfg("jump", "go2").commands.yaw_rate == (-0.8, 0.8)  # the env preset is untouched
    rough = ev.eval_env_cfg("jump", "go2", terrain="rough", roughness=0.08)
    assert (rough.terrain.type, rough.terrain.roughness, rough.terrain.flat_radius) == ("rough", 0.08, 0.0)
    assert make_cfg("jump", "go2").terrain.roughness == 0.04
    with pytest.raises(ValueError, match="roughness"):
        ev.eval_env_cfg("jump", "go2", terrain="rough", roughness=-0.01)
    args = ev.build_parser().parse_args(["--terrain", "rough", "--roughness", "0.08"])
    assert ev.EvalCfg.from_args(args).roughness == 0.08
    assert ev.EvalCfg.from_args(args).settle_s == ev.EvalCfg().settle_s == 0.6
    assert ev.EvalCfg.from_args(ev.build_parser().parse_args(["--settle", "2"])).settle_s == 2.0


def _check_report(report: dict, names: list[str]) -> None:
    assert [c["name"] for c in report["commands"]] == names
    for c in report["commands"]:
        assert set(c["summary"]) == set(ev.ALL_METRICS)
        for t in c["trials"]:
            assert set(t["metrics"]) == set(ev.ALL_METRICS)
            assert {"env", "env_seed", "fell", "num_jumps", "num_success", "jumps"} <= set(t)
    meta = report["meta"]
    assert meta["env_seeds"] == [10_000 + i for i in range(len(names))]
    assert {"body_length", "leg_length", "torque_limits", "dt"} <= set(meta["facts"])


def test_evaluate_writes_json_markdown_and_pngs(tmp_path):
    cmds = [ev.EvalCommand("up-0.55", height=0.55), ev.EvalCommand("fast-yaw", yaw_rate=3.0, height=0.55)]
    cfg = ev.EvalCfg(trials=2, duration_s=1.2, settle_s=0.3)
    with pytest.warns(UserWarning, match="extrapolation"):
        report = ev.evaluate(HopAgent(), "jump", "go2", cmds, cfg, tmp_path, verbose=False)
    loaded = json.loads((tmp_path / "eval.json").read_text())
    _check_report(loaded, ["up-0.55", "fast-yaw"])
    assert loaded == json.loads(json.dumps(report))  # NaN-free, plain JSON
    first = loaded["commands"][0]
    assert first["num_jumps"] >= 2, "the hop agent should jump in both trials"
    assert first["summary"]["apex_height"]["mean"] > 0.4
    assert loaded["commands"][1]["extrapolation"] and not first["extrapolation"]
    md = (tmp_path / "eval.md").read_text()
    assert "Max Height [m]" in md and "| up-0.55 |" in md and "extrapolation" in md
    for name in ("up-0.55_height.png", "up-0.55_joints.png", "fast-yaw_joints.png"):
        assert (tmp_path / name).stat().st_size > 10_000


def test_evaluate_cli_default_commands_on_a_real_checkpoint(tmp_path, capsys):
    """A real (untrained) rsl-rl checkpoint through --checkpoint: every default command, all fields."""
    import torch

    from omninet_gym import make_env
    from omninet_rl.config import make_train_cfg
    from omninet_rl.rsl import OmniNetRunner

    n = torch.get_num_threads()
    torch.set_num_threads(1)
    try:
        cfg = make_train_cfg("cpu", num_envs=2, max_iterations=1)
        env = make_env("jump", "go2", num_envs=2, seed=0)
        with contextlib.redirect_stdout(None):
            runner = OmniNetRunner(env, cfg, log_dir=None, device="cpu", export_on_save=False)
        ckpt = tmp_path / "run" / "model_0.pt"
        ckpt.parent.mkdir()
        runner.save(str(ckpt))
        env.close()
        out = tmp_path / "eval"
        rc = ev.main(["--checkpoint", str(ckpt), "--trials", "1", "--duration", "0.3", "--no-plots",
                      "--out", str(out)])
    finally:
        torch.set_num_threads(n)
    assert rc == 0, capsys.readouterr().err
    report = json.loads((out / "eval.json").read_text())
    _check_report(report, [c.name for c in ev.DEFAULT_COMMANDS])
    assert report["meta"]["training_seed"] == cfg.seed
    assert report["commands"][0]["summary"]["estimator_rmse_height"]["mean"] is not None


def test_evaluate_cli_errors(tmp_path, capsys):
    assert ev.main(["--checkpoint", str(tmp_path / "nope.pt"), "--out", str(tmp_path)]) == 2
    assert "does not exist" in capsys.readouterr().err
    assert ev.main(["--agent", "zero", "--commands", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown commands" in capsys.readouterr().err


def test_evaluate_refuses_the_training_seed():
    agent = ZeroAgent()
    agent.info = {"network": {"train_seed": 10_000}}
    with pytest.raises(ValueError, match="training seed"):
        ev.evaluate(agent, cfg=ev.EvalCfg(trials=1, duration_s=0.1), verbose=False)
    with pytest.raises(ValueError, match="settle"):
        ev.evaluate(ZeroAgent(), cfg=ev.EvalCfg(trials=1, duration_s=0.1, settle_s=-1), verbose=False)


def test_cycle_metrics_span_lift_off_to_lift_off():
    """Two identical jumps 40 steps apart: a cycle moves the base (0.1, 0.8) world at heading 90 deg = 0.8 forward,
    -0.1 lateral; the command is straight forward, so the direction error is atan(0.1 / 0.8)."""
    one = synthetic_trace(yaw_total_deg=0.0)
    two = {k: np.concatenate([v, v[:40]]) if k != "base_xy" else np.concatenate([v, v[:40] + v[-1]])
           for k, v in one.items()}
    two["yaw"] = np.full(len(two["yaw"]), np.pi / 2)
    jumps = ev.find_jumps(two, 0, DT, 0.7, 0.4)
    assert len(jumps) == 2
    j = jumps[0]
    assert j.cycle_forward_distance == pytest.approx(0.8) and j.cycle_lateral_distance == pytest.approx(-0.1)
    assert j.cycle_yaw_deg == pytest.approx(0.0, abs=1e-9)
    assert j.direction_error_deg == pytest.approx(math.degrees(math.atan2(0.1, 0.8)))
    assert math.isnan(jumps[1].cycle_forward_distance)


def test_cli_accepts_seed_and_num_envs_as_aliases():
    args = ev.build_parser().parse_args(["--seed", "20000", "--num-envs", "3"])
    assert args.eval_seed == 20000 and args.trials == 3
    args = ev.build_parser().parse_args([])
    assert args.eval_seed == 10_000 and args.trials == 5


def test_a_single_trial_has_no_spread_and_missing_values_say_why():
    from omninet_rl.evaluation.console import missing_reason
    from omninet_rl.evaluation.metrics import summarize

    s = summarize([{"apex_height": 0.61, "success_rate": 1.0}])
    assert s["apex_height"] == {"mean": 0.61, "std": None, "n": 1}  # not a std of 0 from one trial
    assert missing_reason("apex_height", 0, False, "p") == "(no jumps)"
    assert missing_reason("direction_error_deg", 17, False, "p") == "(no planar velocity commanded)"
    assert "next lift-off" in missing_reason("direction_error_deg", 1, True, "p")
    assert "next lift-off" in missing_reason("cycle_yaw_deg", 1, False, "p")
    assert missing_reason("estimator_rmse_height", 5, True, "zero") == "(zero has no estimator)"


def test_a_scripted_run_reports_each_segment_apart():
    from omninet_rl.evaluation.console import segment_table

    labels = ["stand"] * 10 + ["up-0.6"] * 10 + ["forward"] * 10
    nan = float("nan")
    jumps = [
        {"liftoff": 12, "success": True, "apex_height": 0.60, "cycle_forward_distance": 0.0,
         "cycle_lateral_distance": 0.0, "cycle_yaw_deg": 1.0},
        {"liftoff": 15, "success": False, "apex_height": 0.52, "cycle_forward_distance": nan,
         "cycle_lateral_distance": nan, "cycle_yaw_deg": nan},
        {"liftoff": 25, "success": True, "apex_height": 0.55, "cycle_forward_distance": 0.7,
         "cycle_lateral_distance": 0.1, "cycle_yaw_deg": -3.0},
    ]
    rows = segment_table(jumps, labels)
    assert [r["segment"] for r in rows] == ["stand", "up-0.6", "forward"]
    assert (rows[0]["jumps"], rows[0]["apex"]) == (0, None)
    assert (rows[1]["jumps"], rows[1]["successful"]) == (2, 1) and rows[1]["apex"] == pytest.approx(0.56)
    assert rows[1]["fwd"] == 0.0 and rows[2]["fwd"] == pytest.approx(0.7)  # NaN cycles left out


def test_env_flags_reach_the_evaluation_env():
    """``--env.<path>`` of ``evaluate`` / ``play.py --eval`` is set last on the evaluation env."""
    args = ev.build_parser().parse_args(["--agent", "zero", "--env.terrain.roughness", "0.02",
                                         "--env.commands.stand_height", "0.3"])
    cfg = ev.EvalCfg.from_args(args)
    assert cfg.env_fields == {"terrain.roughness": 0.02, "commands.stand_height": 0.3}
    env_cfg = ev.eval_env_cfg("jump", "go2", "rough", env_fields=cfg.env_fields)
    assert env_cfg.terrain.type == "rough" and env_cfg.terrain.roughness == 0.02
    assert env_cfg.commands.stand_height == 0.3
