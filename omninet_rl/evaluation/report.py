"""The evaluation's markdown report (``eval.md``): the paper's Table IV layout, distances, torques, motors, RMSE."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from omninet_rl.evaluation.metrics import (
    FIRST_JUMP_METRICS,
    JOINT_TYPES,
    METRIC_LABELS,
    MOTOR_METRICS,
    RMSE_METRICS,
    TORQUE_METRICS,
)


def fmt_summary(s: dict[str, Any] | None, digits: int = 3) -> str:
    if not s or s.get("mean") is None:
        return "–"
    std = s.get("std")
    return f"{s['mean']:.{digits}f} ({std:.{digits}f})" if std is not None else f"{s['mean']:.{digits}f}"


def _table(report: dict[str, Any], keys: Sequence[str], digits: int = 3) -> str:
    head = "| Command | " + " | ".join(METRIC_LABELS[k] for k in keys) + " |"
    sep = "|---|" + "---|" * len(keys)
    rows = [f"| {c['name']} | " + " | ".join(fmt_summary(c["summary"][k], digits) for k in keys) + " |"
            for c in report["commands"]]
    return "\n".join([head, sep, *rows])


def markdown_report(report: dict[str, Any]) -> str:
    """``eval.md``: Table IV layout (mean (std) over trials), Table III lengths, torques, estimator, counts."""
    m = report["meta"]
    facts = m.get("facts", {})
    lines = [
        f"# Evaluation: {m['policy']} ({m['task']}, {m['robot']})",
        "",
        f"{m['eval']['trials']} trials per command, {m['eval']['duration_s']} s each after {m['eval']['settle_s']} s "
        f"of standing; env seeds {m['env_seeds']} (training seed: {m['training_seed']}; {m['training_seeds_note']}); "
        f"randomisation {'on' if m['eval']['randomize'] else 'off'}, terrain {m['eval']['terrain']}, "
        f"controller {'on' if m['eval']['controller'] else 'off'}. Values are mean (sample std) over trials; "
        "a trial's value is the mean over its jumps. Definitions: omninet_rl/evaluation/metrics.py "
        "(docs/notes/sources.md §S8).",
        "",
        "## Jumping performance (paper Table IV layout)",
        "",
        _table(report, ["success_rate", "apex_height", "max_base_speed", "min_feet_height_body", "aerial_time"], 4),
        "",
        "The first jump of each trial alone (taken from the stand of the settling time, the others from a landing):",
        "",
        _table(report, list(FIRST_JUMP_METRICS), 3),
        "",
        "## Jump distance and length (paper Table III: length / body length)",
        "",
        f"Body length {facts.get('body_length', float('nan')):.3f} m, leg length (thigh + calf) "
        f"{facts.get('leg_length', float('nan')):.3f} m.",
        "",
        _table(report, ["forward_distance", "lateral_distance", "jump_length", "jump_length_over_body",
                        "jump_length_over_leg", "yaw_per_jump_deg"]),
        "",
        "Per jump cycle (one lift-off to the next: flight plus stance):",
        "",
        _table(report, ["cycle_forward_distance", "cycle_lateral_distance", "cycle_yaw_deg", "direction_error_deg"]),
        "",
        "## Peak joint torques in the jump window (max over legs) vs the actuator limits",
        "",
        "Limits [N m]: " + ", ".join(f"{n} {v:g}" for n, v in zip(JOINT_TYPES, facts.get("torque_limits", [])[:3])),
        "",
        _table(report, list(TORQUE_METRICS), 2),
        "",
        f"## Motors ({facts.get('motor', {}).get('model', '?')}): peak joint speeds and share of jump steps on the "
        "torque-speed limit",
        "",
        _table(report, list(MOTOR_METRICS), 3),
        "",
        "## Estimator RMSE (all steps after settling; height also over the flight steps of the jumps)",
        "",
        _table(report, list(RMSE_METRICS), 4),
        "",
        "## Counts",
        "",
        "| Command | Jumps | Successful | Falls | Extrapolation |",
        "|---|---|---|---|---|",
    ]
    for c in report["commands"]:
        extra = "; ".join(c["extrapolation"]) or "–"
        lines.append(f"| {c['name']} | {c['num_jumps']} | {c['num_success']} | {c['falls']} | {extra} |")
    return "\n".join(lines) + "\n"
