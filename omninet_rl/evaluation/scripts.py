"""Scoring a timed command script (``evaluate --script paper``): K trials of the whole sequence, scored per segment.

The paper's demo (Sec. III-D, Fig. 8) is a sequence, not one command: stand, trot, jump up, stand, jump forward,
sideways, turning, trot. Every trial runs the script through the same loop as ``play.py --script`` (the switching
controller with ``--controller``) and is scored per segment:

* jump segments (height command >= the jump threshold): jumps lifting off inside the segment, their success rate
  (+-0.04 m), apex, and per jump cycle the heading-frame forward / lateral distance and the heading change;
* stand segments (no velocity, no jump): base height std and planar drift speed over the segment after its first
  ``settle_s`` (the landing of the jump before it);
* trot segments (velocity, no jump): mean body-frame v_x, v_y and yaw rate after the first ``settle_s``;
* every trial: whether and in which segment it fell;
* with the controller: the jump -> stand switches and their lag behind the true touch-down (the switch rule runs on
  the estimated height; the lag shows how far the estimate's landing is from the real one), the trot <-> jump
  policy switches, and the lag between a jump request and the jump policy taking over.
"""

from __future__ import annotations

import enum
from typing import Any

import numpy as np

from omninet_rl.deploy.controller import Net, SwitchCfg
from omninet_rl.evaluation.commands import CommandSource, Segment
from omninet_rl.evaluation.metrics import find_jumps, leg_length
from omninet_rl.evaluation.rollout import rollout
from omninet_rl.evaluation.trace import Trace
from omninet_rl.evaluation.trials import open_trials


class SegmentKind(enum.StrEnum):
    """What a segment asks for."""

    JUMP = "jump"
    STAND = "stand"
    TROT = "trot"


def segment_kind(seg: Segment, jump_min_height: float) -> SegmentKind:
    """``jump`` (height command at or above the jump threshold), ``trot`` (a velocity, no jump) or ``stand``."""
    if seg.height >= jump_min_height:
        return SegmentKind.JUMP
    if abs(seg.vx) > 1e-6 or abs(seg.vy) > 1e-6 or abs(seg.yaw_rate) > 1e-6:
        return SegmentKind.TROT
    return SegmentKind.STAND


def _mean(values: list[float]) -> float:
    vals = [v for v in values if np.isfinite(v)]
    return float(np.mean(vals)) if vals else float("nan")


def _segment_scores(kind: str, tr: dict[str, np.ndarray], jumps: list, lo: int, hi: int, settle: int,
                    dt: float) -> dict:
    """One trial's scores of one segment [lo, hi) of its trace ``tr`` (cut at a fall)."""
    hi_t = min(hi, len(tr["active"]))
    out: dict[str, Any] = {"steps": max(0, hi_t - lo)}
    if kind == SegmentKind.JUMP:
        mine = [j for j in jumps if lo <= j.liftoff < hi]
        out.update(num_jumps=len(mine), num_success=int(sum(j.success for j in mine)),
                   apex=_mean([j.apex_height for j in mine]),
                   forward=_mean([j.forward_distance for j in mine]),
                   lateral=_mean([j.lateral_distance for j in mine]),
                   yaw_deg=_mean([j.yaw_per_jump_deg for j in mine]),
                   cycle_forward=_mean([j.cycle_forward_distance for j in mine]),
                   cycle_lateral=_mean([j.cycle_lateral_distance for j in mine]),
                   cycle_yaw_deg=_mean([j.cycle_yaw_deg for j in mine]))
        return out
    a = lo + settle
    if hi_t - a < 5:
        return out
    if kind == SegmentKind.STAND:
        h = tr["base_height"][a:hi_t]
        xy = tr["base_xy"][a:hi_t]
        out.update(height_mean=float(h.mean()), height_std=float(h.std()),
                   drift_speed=float(np.linalg.norm(xy[-1] - xy[0]) / ((hi_t - 1 - a) * dt)))
    else:
        v = tr["lin_vel_b"][a:hi_t]
        yaw = np.unwrap(tr["yaw"][a:hi_t])
        out.update(vx=float(v[:, 0].mean()), vy=float(v[:, 1].mean()),
                   yaw_rate=float((yaw[-1] - yaw[0]) / ((hi_t - 1 - a) * dt)))
    return out


def _switch_lags(tr: dict[str, np.ndarray], jump_min_height: float) -> tuple[list[int], list[int]]:
    """(steps from each true touch-down to the next jump -> stand switch, steps from each jump request to the jump
    policy running) of one trial."""
    touchdowns = np.flatnonzero(tr["touchdown"])
    switches = np.flatnonzero(tr["switched"])
    land = []
    for s in switches:
        before = touchdowns[touchdowns <= s]
        if len(before):
            land.append(int(s - before[-1]))
    jump_req = tr["user_command"][:, 3] >= jump_min_height
    starts = np.flatnonzero(jump_req & ~np.concatenate([[False], jump_req[:-1]]))
    net = tr["net"]
    take = []
    for s in starts:
        on = np.flatnonzero(net[s:] == int(Net.JUMP))
        if len(on):
            take.append(int(on[0]))
    return land, take


def evaluate_script(agent: Any, script: tuple[Segment, ...], task: str, robot: str, cfg: Any, env_seed: int,
                    trot_agent: Any = None, switch_cfg: SwitchCfg | None = None) -> dict[str, Any]:
    """K = ``cfg.trials`` trials of ``script``; returns {segments: [...], trials: [...], summary: {...}}."""
    env, loop = open_trials(agent, task, robot, cfg, env_seed, trot_agent, switch_cfg)
    try:
        dt = env.step_dt
        source = CommandSource(script=script, dt=dt)
        steps = int(source.num_steps or 0)
        trace = Trace(cfg.trials, dt)
        result = rollout(env, loop, lambda k: np.tile(source.at(k)[0], (cfg.trials, 1)), steps, trace)
        jump_min = env.cfg.commands.jump_min_height
        bl, ll = env.robot.body_length, leg_length(env.model)
    finally:
        env.close()
    bounds = [0, *source.bounds.tolist()]
    kinds = [segment_kind(s, jump_min) for s in script]
    settle = round(cfg.settle_s / dt)
    trials = []
    for i in range(cfg.trials):
        tr = trace.env(i)
        jumps = find_jumps(tr, i, dt, bl, ll, cfg.landing_window_s, min_rise=cfg.min_rise)
        fell = bool(result.terminated[i])
        fall_seg = None
        if fell:
            end = len(tr["active"])
            fall_seg = min(int(np.searchsorted(source.bounds, end - 1, side="right")), len(script) - 1)
        land, take = _switch_lags(tr, jump_min) if cfg.controller else ([], [])
        trials.append({
            "env": i, "fell": fell, "fall_segment": fall_seg,
            "segments": [_segment_scores(kinds[s], tr, jumps, bounds[s], bounds[s + 1], settle, dt)
                         for s in range(len(script))],
            "switch_lag_steps": land, "jump_takeover_steps": take,
            "num_policy_switches": int((np.diff(tr["net"]) != 0).sum()) if cfg.controller else None,
        })
    segments = []
    for s, seg in enumerate(script):
        rows = [t["segments"][s] for t in trials if t["segments"][s]["steps"] > 0]
        agg: dict[str, Any] = {"label": seg.label, "kind": kinds[s], "command": seg.array().tolist(),
                               "duration_s": seg.duration_s, "trials": len(rows),
                               "falls": sum(1 for t in trials if t["fall_segment"] == s)}
        for key in sorted({k for r in rows for k in r} - {"steps", "num_jumps", "num_success"}):
            agg[key] = _mean([r[key] for r in rows if key in r])
        if kinds[s] == SegmentKind.JUMP:
            agg["num_jumps"] = int(sum(r.get("num_jumps", 0) for r in rows))
            agg["num_success"] = int(sum(r.get("num_success", 0) for r in rows))
        segments.append(agg)
    lags = [x for t in trials for x in t["switch_lag_steps"]]
    takes = [x for t in trials for x in t["jump_takeover_steps"]]
    summary = {
        "trials": cfg.trials, "falls": int(sum(t["fell"] for t in trials)), "duration_s": steps * dt,
        "switches": len(lags), "switch_lag_s_mean": float(np.mean(lags) * dt) if lags else None,
        "switch_lag_s_max": float(np.max(lags) * dt) if lags else None,
        "jump_takeover_s_max": float(np.max(takes) * dt) if takes else None,
    }
    return {"segments": segments, "trials": trials, "summary": summary}


def markdown_script_report(name: str, report: dict[str, Any]) -> str:
    """The per-segment table of :func:`evaluate_script`'s report."""
    s = report["summary"]
    lines = [f"# Script `{name}`: {s['trials']} trials, {s['falls']} falls", ""]
    if s["switches"]:
        lines += [f"jump -> stand switches: {s['switches']}, lag behind the true touch-down mean "
                  f"{s['switch_lag_s_mean']:.3f} s, max {s['switch_lag_s_max']:.3f} s; jump request -> jump policy "
                  f"max {s['jump_takeover_s_max'] or 0.0:.2f} s", ""]
    lines += ["| segment | command (vx, vy, yaw, h) | falls | result |", "|---|---|---|---|"]
    for g in report["segments"]:
        cmd = ", ".join(f"{v:g}" for v in g["command"])
        if g["kind"] == SegmentKind.JUMP:
            res = (f"{g['num_success']}/{g['num_jumps']} jumps successful, apex {g.get('apex', float('nan')):.3f} m, "
                   f"per jump {g.get('forward', float('nan')):.2f} m fwd, {g.get('lateral', float('nan')):.2f} m side, "
                   f"{g.get('yaw_deg', float('nan')):.0f} deg")
        elif g["kind"] == SegmentKind.STAND:
            res = (f"height {g.get('height_mean', float('nan')):.3f} m, std {g.get('height_std', float('nan')):.4f} m, "
                   f"drift {g.get('drift_speed', float('nan')):.3f} m/s")
        else:
            res = (f"v_x {g.get('vx', float('nan')):.2f}, v_y {g.get('vy', float('nan')):.2f} m/s, yaw rate "
                   f"{g.get('yaw_rate', float('nan')):.2f} rad/s")
        lines.append(f"| {g['label']} | {cmd} | {g['falls']} | {res} |")
    return "\n".join(lines) + "\n"


__all__ = ["SegmentKind", "evaluate_script", "markdown_script_report", "segment_kind"]
