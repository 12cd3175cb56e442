"""Distributions of the long and turning jumps of one or more policies, from ``evaluate``'s ``eval.json`` files.

    python bench/eval/jump_distributions.py --label shipped eval/a/long/eval.json eval/a/far/eval.json \\
        --label recipe eval/b/long/eval.json eval/b/far/eval.json --out docs/img/jump_distributions.png

Two panels: the per-cycle forward distance of every jump on a straight forward command (v_x > 0, v_y = 0; lift-off to the next lift-off,
in the heading frame at lift-off) and the per-cycle heading change of every jump on a command with a yaw rate
(its magnitude), one histogram per policy, with the paper's real-Go2 figures as lines (1.6 body lengths forward,
Table III; a 270° turning jump, Fig. 7). Prints each policy's median, 90th percentile and best.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from omninet_robots import ROBOTS


def cycles(paths: list[Path]) -> tuple[list[float], list[float]]:
    """Per-cycle forward distances [m] of the forward commands and |heading change| [deg] of the turning ones."""
    forward: list[float] = []
    turning: list[float] = []
    for path in paths:
        for c in json.loads(path.read_text())["commands"]:
            cmd = c["command"]
            vx, vy, yaw = cmd.get("vx", 0.0), cmd.get("vy", 0.0), cmd.get("yaw_rate", 0.0)
            for t in c["trials"]:
                for j in t["jumps"]:
                    if vx > 0 and vy == 0 and _finite(j.get("cycle_forward_distance")):
                        forward.append(j["cycle_forward_distance"])
                    if yaw != 0 and _finite(j.get("cycle_yaw_deg")):
                        turning.append(abs(j["cycle_yaw_deg"]))
    return forward, turning


def _finite(x: float | None) -> bool:
    return x is not None and math.isfinite(x)


def _quantile(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(q * len(s)))] if s else float("nan")


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("--label", action="append", nargs="+", required=True, metavar=("NAME", "EVAL_JSON"),
                    help="a policy's name, then its eval.json files")
    ap.add_argument("--out", type=Path, required=True)
    a = ap.parse_args()
    fig, (ax_f, ax_y) = plt.subplots(1, 2, figsize=(11, 3.8))
    for name, *files in a.label:
        forward, turning = cycles([Path(f) for f in files])
        for ax, xs, unit in ((ax_f, forward, "m"), (ax_y, turning, "deg")):
            if xs:
                ax.hist(xs, bins=40, histtype="step", linewidth=1.5, label=f"{name} ({len(xs)} jumps)")
                print(f"{name}: {len(xs)} jumps, median {_quantile(xs, 0.5):.2f} {unit}, "
                      f"p90 {_quantile(xs, 0.9):.2f} {unit}, best {max(xs):.2f} {unit}")
    ax_f.axvline(1.6 * ROBOTS["go2"].body_length, color="k", linestyle="--", label="paper: 1.6 body lengths")
    ax_y.axvline(270.0, color="k", linestyle="--", label="paper: 270° turning jump")
    ax_f.set_xlabel("forward distance per cycle [m]")
    ax_y.set_xlabel("|heading change| per cycle [deg]")
    for ax in (ax_f, ax_y):
        ax.set_ylabel("jumps")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=90)
    print(f"wrote {a.out}")


if __name__ == "__main__":
    main()
