"""The metrics ``play.py`` prints at the end of a run: the paper's jump metrics of the recorded trace (each env one
trial), velocity tracking, and one line per script segment."""

from __future__ import annotations

import math
from dataclasses import asdict
from typing import Any

import numpy as np

from omninet_rl.evaluation.metrics import METRIC_LABELS, find_jumps, leg_length, summarize, torque_limits, trial_metrics


def segment_table(jumps: list[dict[str, Any]], labels: list[Any]) -> list[dict[str, Any]]:
    """Jumps grouped by the script segment their lift-off fell in (segments in script order, a label per step):
    count, successes, mean apex and mean forward / lateral / yaw per cycle of each segment."""
    rows: dict[str, dict[str, Any]] = {}
    order: list[str] = []
    for lab in labels:
        if str(lab) not in rows:
            rows[str(lab)] = {"segment": str(lab), "jumps": 0, "successful": 0, "apex": [], "fwd": [], "lat": [],
                              "yaw": []}
            order.append(str(lab))
    for j in jumps:
        k = min(max(int(j["liftoff"]), 0), len(labels) - 1)
        r = rows[str(labels[k])]
        r["jumps"] += 1
        r["successful"] += int(j["success"])
        r["apex"].append(j["apex_height"])
        for key, name in (("fwd", "cycle_forward_distance"), ("lat", "cycle_lateral_distance"),
                          ("yaw", "cycle_yaw_deg")):
            if math.isfinite(j[name]):
                r[key].append(j[name])
    out = []
    for lab in order:
        r = rows[lab]
        mean = {k: (sum(r[k]) / len(r[k]) if r[k] else None) for k in ("apex", "fwd", "lat", "yaw")}
        out.append({"segment": lab, "jumps": r["jumps"], "successful": r["successful"], **mean})
    return out


def print_segments(jumps: list[dict[str, Any]], labels: list[Any]) -> None:
    """One line per script segment (:func:`segment_table`)."""
    def f(v: float | None, fmt: str) -> str:
        return "–" if v is None else format(v, fmt)

    print("[play] per script segment (jumps by the segment of their lift-off):")
    for r in segment_table(jumps, labels):
        print(f"  {r['segment']:<18} jumps {r['jumps']:3d} ({r['successful']} successful)  apex {f(r['apex'], '.3f')} m"
              f"  per cycle: forward {f(r['fwd'], '+.2f')} m, lateral {f(r['lat'], '+.2f')} m, yaw "
              f"{f(r['yaw'], '+.0f')} deg")


def velocity_tracking(trace: Any, dt: float, skip_s: float = 1.0) -> dict[str, tuple[float, float]]:
    """Mean commanded vs achieved v_x, v_y (body frame) and yaw rate over all envs, after ``skip_s``."""
    a = trace.arrays
    k0 = min(round(skip_s / dt), max(len(a["active"]) - 2, 0))
    act = a["active"][k0:].astype(bool)
    if not act.any():
        return {}
    cmd = a["user_command"][k0:]
    v = a["lin_vel_b"][k0:]
    heading = np.unwrap(a["yaw"], axis=0)
    yaw_rate = (np.diff(heading, axis=0, prepend=heading[:1]) / dt)[k0:]
    out = {}
    for name, c, x in (("v_x", cmd[..., 0], v[..., 0]), ("v_y", cmd[..., 1], v[..., 1]),
                       ("yaw rate", cmd[..., 2], yaw_rate)):
        out[name] = (float(c[act].mean()), float(x[act].mean()))
    return out


def print_metrics(trace: Any, env: Any, terminations: int, controller: bool, agent: Any) -> dict[str, Any]:
    """The paper's jump metrics of this run (each env is one trial), printed as a table; returned as a dict."""
    dt = env.step_dt
    trials, jumps_all = [], []
    for i in range(trace.num_envs):
        tr = trace.env(i)
        jumps = find_jumps(tr, i, dt, env.robot.body_length, leg_length(env.model))
        jumps_all += jumps
        trials.append(trial_metrics(tr, jumps, torque_limits(env.model)))
    summary = summarize(trials)
    n_succ = sum(j.success for j in jumps_all)
    print(f"[play] jumps: {len(jumps_all)} ({n_succ} successful, ±0.04 m rule) over {trace.num_envs} env(s); "
          f"terminations: {terminations}")
    if controller:
        sw = int(trace.arrays["switched"].sum())
        nets = trace.arrays["net"]
        changes = int((np.diff(nets, axis=0) != 0).sum()) if len(nets) > 1 else 0
        print(f"[play] controller: {sw} jump->stand switches, {changes} policy changes (trot<->jump), "
              f"{terminations} terminations")
    tracking = velocity_tracking(trace, dt)
    if env.cfg.task == "trot" or not jumps_all:
        print("[play] velocity tracking (mean after the first second, body frame): "
              + ", ".join(f"{k} commanded {c:+.2f} achieved {a:+.2f}" for k, (c, a) in tracking.items()))
        if env.cfg.task == "trot":
            return {"tracking": tracking}
    keys = ["success_rate", "apex_height", "max_base_speed", "min_feet_height_body", "aerial_time",
            "forward_distance", "lateral_distance", "jump_length_over_body", "yaw_per_jump_deg",
            "cycle_forward_distance", "cycle_lateral_distance", "cycle_yaw_deg", "direction_error_deg",
            "peak_torque_hip", "peak_torque_thigh", "peak_torque_calf",
            "peak_torque_ratio_hip", "peak_torque_ratio_thigh", "peak_torque_ratio_calf",
            "peak_joint_speed_hip", "peak_joint_speed_thigh", "peak_joint_speed_calf",
            "motor_limit_share_hip", "motor_limit_share_thigh", "motor_limit_share_calf",
            "estimator_rmse_height", "estimator_rmse_feet", "estimator_rmse_vel"]
    width = max(len(METRIC_LABELS[k]) for k in keys)
    planar = any(math.hypot(j.command[0], j.command[1]) > 1e-6 for j in jumps_all)
    for k in keys:
        s = summary[k]
        if s["mean"] is None:
            val = "– " + missing_reason(k, len(jumps_all), planar, agent.name)
        else:
            val = f"{s['mean']:.4f}" + (f" ± {s['std']:.4f}" if s["std"] is not None else "") + f" (n={s['n']})"
            if k == "success_rate" and not jumps_all:
                val += " (no jumps)"
        print(f"  {METRIC_LABELS[k]:<{width}}  {val}")
    if jumps_all:
        print("  (n: trials with a value; ± the sample std over them. '/ limit': peak torque over the motor's nominal "
              "peak, above 1 where the motor-strength randomisation made that robot's motor stronger)")
    return {"summary": summary, "jumps": [asdict(j) for j in jumps_all]}


def missing_reason(key: str, num_jumps: int, planar_command: bool, agent_name: str) -> str:
    """Why a metric has no value: no jumps, no planar velocity commanded, a single jump (no cycle), no estimator."""
    if key.startswith("estimator_rmse"):
        return f"({agent_name} has no estimator)"
    if num_jumps == 0:
        return "(no jumps)"
    if key == "direction_error_deg" and not planar_command:
        return "(no planar velocity commanded)"
    if key.startswith("cycle_") or key == "direction_error_deg":
        return "(a cycle needs a next lift-off: one jump per trial)"
    return "(no finite value)"


__all__ = ["missing_reason", "print_metrics", "print_segments", "segment_table", "velocity_tracking"]
