"""Where the up-jumps of an evaluation miss: the first jump of each trial (from the stand of the settling time)
against the second and the later ones, and the first jumps by how soon after the command they left the ground.

    python bench/eval/first_jumps.py eval/<out>/omni/eval.json [more eval.json ...]

Per up-jump command (no planar velocity): success rate / mean signed apex error [m] of the first, the second and the
later jumps, jumps per trial, the trials that never jump and do not fall (stand-throughs), falls; then the first
jumps binned by lift-off time after the command (a first jump that leaves within 0.2 s takes off from a stand that
has not settled). Reads ``evaluate``'s eval.json only.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

LIFTOFF_BINS_S = ((0.0, 0.2), (0.2, 0.3), (0.3, 0.4), (0.4, 99.0))
"""Lift-off time after the command [s] of the first-jump bins."""


def _stats(jumps: list[dict[str, Any]], height: float) -> str:
    if not jumps:
        return "-"
    success = sum(bool(j["success"]) for j in jumps) / len(jumps)
    error = sum(j["apex_height"] - height for j in jumps) / len(jumps)
    return f"{success:.2f} / {error:+.3f}"


def up_jump_rows(report: dict[str, Any]) -> list[dict[str, Any]]:
    """One row per up-jump command of an eval.json report: its first, second and later jumps and its first jumps by
    lift-off time."""
    dt = report["meta"]["facts"]["dt"]
    settle = report["meta"]["facts"]["settle_steps"]
    rows = []
    for c in report["commands"]:
        cmd = c["command"]
        if any(abs(cmd.get(k) or 0.0) > 0 for k in ("vx", "vy", "yaw_rate")):
            continue
        h = cmd["height"]
        trials = c["trials"]
        first = [t["jumps"][0] for t in trials if t["jumps"]]
        bins = {}
        for lo, hi in LIFTOFF_BINS_S:
            picked = [j for j in first if lo <= (j["liftoff"] - settle) * dt < hi]
            bins[f"{lo:.1f}-{hi:.1f} s" if hi < 99 else f">{lo:.1f} s"] = (len(picked), _stats(picked, h))
        rows.append({
            "name": c["name"], "height": h,
            "first": _stats(first, h),
            "second": _stats([t["jumps"][1] for t in trials if len(t["jumps"]) > 1], h),
            "later": _stats([j for t in trials for j in t["jumps"][2:]], h),
            "jumps_per_trial": sum(len(t["jumps"]) for t in trials) / max(1, len(trials)),
            "stand_throughs": f"{sum(t['num_jumps'] == 0 and not t['fell'] for t in trials)} of {len(trials)}",
            "falls": c["falls"], "first_by_liftoff": bins,
        })
    return rows


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("reports", nargs="+", type=Path, help="eval.json files of python -m omninet_rl.evaluate")
    args = p.parse_args()
    for path in args.reports:
        rows = up_jump_rows(json.loads(path.read_text()))
        print(f"## {path}\n")
        print("| command | first jump: success / apex error | second | later | jumps per trial | never jump | falls |")
        print("|---|---|---|---|---|---|---|")
        for r in rows:
            print(f"| {r['name']} | {r['first']} | {r['second']} | {r['later']} | {r['jumps_per_trial']:.1f} | "
                  f"{r['stand_throughs']} | {r['falls']} |")
        print("\nFirst jumps by lift-off time after the command (count: success / apex error):\n")
        print("| command | " + " | ".join(rows[0]["first_by_liftoff"]) + " |" if rows else "(no up-jump commands)")
        if rows:
            print("|---|" + "---|" * len(rows[0]["first_by_liftoff"]))
            for r in rows:
                cells = [f"{n}: {s}" for n, s in r["first_by_liftoff"].values()]
                print(f"| {r['name']} | " + " | ".join(cells) + " |")
        print()


if __name__ == "__main__":
    main()
