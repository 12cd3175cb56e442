"""Print the per-command results table of docs/notes/results.md from an ``eval.json`` of ``python -m omninet_rl.evaluate``.

    python bench/eval/results_table.py eval/jump-go2/eval.json

Columns: jumps, successful jumps, trial-mean success, apex, per-cycle forward / lateral distance and heading
change, direction error, feet height in flight (body frame), peak calf speed, share of jump steps with the calf on
its motor limit, estimated base height RMSE, falls. Also the best single cycle forward distance per command and the
falls over all trials.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

COLUMNS = (
    ("trial-mean success", "success_rate", "{:.2f}"),
    ("apex [m]", "apex_height", "{:.3f}"),
    ("forward / cycle [m]", "cycle_forward_distance", "{:.3f}"),
    ("lateral / cycle [m]", "cycle_lateral_distance", "{:.3f}"),
    ("yaw / cycle [°]", "cycle_yaw_deg", "{:.1f}"),
    ("direction error [°]", "direction_error_deg", "{:.0f}"),
    ("feet height in flight (body) [m]", "min_feet_height_body", "{:.3f}"),
    ("peak calf speed [rad/s]", "peak_joint_speed_calf", "{:.1f}"),
    ("calf on motor limit", "motor_limit_share_calf", "{:.3f}"),
    ("height RMSE [m]", "estimator_rmse_height", "{:.3f}"),
)


def _fmt(fmt: str, value: float | None) -> str:
    return "–" if value is None or not math.isfinite(value) else fmt.format(value)


def table(report: dict) -> str:
    """The markdown table and a summary line of one evaluation report."""
    head = ["command", "jumps", "successful", *(c[0] for c in COLUMNS), "falls / trials"]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    falls = trials = 0
    best = []
    for c in report["commands"]:
        s = c["summary"]
        n = len(c["trials"])
        falls, trials = falls + c["falls"], trials + n
        row = [c["name"], str(c["num_jumps"]), str(c["num_success"])]
        row += [_fmt(fmt, (s.get(key) or {}).get("mean")) for _, key, fmt in COLUMNS]
        row.append(f"{c['falls']} / {n}")
        lines.append("| " + " | ".join(row) + " |")
        cycles = [j["cycle_forward_distance"] for t in c["trials"] for j in t["jumps"]
                  if j.get("cycle_forward_distance") is not None and math.isfinite(j["cycle_forward_distance"])]
        if cycles and abs(c["command"].get("vx", 0.0)) > 0:
            best.append(f"{c['name']} {max(cycles, key=abs):.2f} m")
    out = "\n".join(lines) + f"\n\nFalls: {falls} of {trials} trials ({100 * falls / max(trials, 1):.1f} %)."
    if best:
        out += " Best single cycle forward: " + ", ".join(best) + "."
    return out + "\n"


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("eval_json", type=Path)
    print(table(json.loads(ap.parse_args().eval_json.read_text())), end="")


if __name__ == "__main__":
    main()
