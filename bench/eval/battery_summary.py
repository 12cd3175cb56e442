"""The headline numbers of a jump policy from the folders ``bench/eval_battery.sh`` wrote.

    python bench/eval/battery_summary.py eval/battery-go2            # markdown: one line per number
    python bench/eval/battery_summary.py eval/battery-go2 --json     # the same as JSON (keys of jump.headline.json)
    python bench/eval/battery_summary.py eval/a eval/b               # side by side

Vertical success is the share of jumps whose apex is within ±4 cm of the command (``num_success / num_jumps``),
so a trial that stands through its command does not lower it: ``vertical_trials_without_a_jump`` counts those;
"per cycle" is the base displacement from one lift-off to the next, averaged over the trials; a range is the two
commands of a pair (left / right, 0.55 / 0.60 m). A part the battery did not run is left out.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path
from typing import Any


def _load(path: Path) -> dict[str, Any] | None:
    for name in ("eval.json", "script.json"):
        if (path / name).is_file():
            return json.loads((path / name).read_text())
    return None


def _by_name(report: dict[str, Any]) -> dict[str, dict[str, Any]]:
    return {c["name"]: c for c in report["commands"]}


def _mean(c: dict[str, Any], key: str) -> float:
    value = (c["summary"].get(key) or {}).get("mean")
    return float("nan") if value is None else float(value)


def _round(x: float, digits: int | None = None) -> float | int | None:
    """``round`` that leaves a missing value (NaN: a command without jumps) as None."""
    return None if not math.isfinite(x) else round(x, digits) if digits is not None else round(x)


def _pct(c: dict[str, Any]) -> float:
    return 100.0 * c["num_success"] / max(c["num_jumps"], 1)


def _best_cycle(c: dict[str, Any]) -> float:
    """The longest single forward cycle of a command's jumps (-inf without any, so it never wins a ``max``)."""
    cycles = [j["cycle_forward_distance"] for t in c["trials"] for j in t["jumps"]
              if j.get("cycle_forward_distance") is not None and math.isfinite(j["cycle_forward_distance"])]
    return max(cycles, default=float("-inf"))


def _falls(report: dict[str, Any]) -> list[int]:
    return [sum(c["falls"] for c in report["commands"]), sum(len(c["trials"]) for c in report["commands"])]


def summarize(folder: Path) -> dict[str, Any]:
    """The headline numbers of one battery folder (keys as in ``robots/<robot>/policies/jump.headline.json``)."""
    out: dict[str, Any] = {}
    omni = _load(folder / "omni")
    if omni is not None:
        c = _by_name(omni)
        ups = [c[f"up-{h}"] for h in ("0.45", "0.50", "0.55", "0.60", "0.66")]
        out["vertical_success_pct"] = [_round(_pct(u)) for u in ups]
        out["vertical_trials_without_a_jump"] = [sum(1 for t in u["trials"] if t["num_jumps"] == 0 and not t["fell"])
                                              for u in ups]
        out["first_jump_success_055_060_066"] = [_round(_mean(c[f"up-{h}"], "first_jump_success"), 2)
                                                 for h in ("0.55", "0.60", "0.66")]
        out["forward_per_cycle_m"] = [_round(_mean(c[n], "cycle_forward_distance"), 2)
                                      for n in ("forward-1.0", "forward-1.5")]
        out["forward_15_success"] = _round(_mean(c["forward-1.5"], "success_rate"), 2)
        out["side_05_per_cycle_m"] = [_round(_mean(c[n], "cycle_lateral_distance"), 2)
                                      for n in ("side-left", "side-right")]
        out["yaw_25_per_cycle_deg"] = [_round(_mean(c[n], "cycle_yaw_deg")) for n in ("yaw-left", "yaw-right")]
        out["tuck_at_066_m"] = _round(_mean(c["up-0.66"], "min_feet_height_body"), 3)
        rmse = [_mean(x, "estimator_rmse_height_flight") for x in omni["commands"]]
        out["rmse_flight_cm"] = [_round(100 * min(rmse), 1), _round(100 * max(rmse), 1)]
        out["falls_flat"] = _falls(omni)
    long = _load(folder / "long")
    if long is not None:
        c = _by_name(long)
        out["long_per_cycle_m"] = {n: _round(_mean(x, "cycle_forward_distance"), 2) for n, x in c.items()}
        out["long_success"] = {n: _round(_mean(x, "success_rate"), 2) for n, x in c.items()}
        out["best_cycle_m"] = _round(max(_best_cycle(x) for x in c.values()), 2)
        out["falls_long"] = _falls(long)
    wide = _load(folder / "wide")
    if wide is not None:
        c = _by_name(wide)
        out["side_08_per_cycle_m"] = [_round(_mean(c[n], "cycle_lateral_distance"), 2)
                                      for n in ("side-left-0.8-h0.55", "side-right-0.8-h0.55")]
        out["yaw_35_per_cycle_deg"] = [_round(_mean(c[n], "cycle_yaw_deg"))
                                       for n in ("yaw-left-3.5-h0.55", "yaw-right-3.5-h0.55")]
        out["wide_success"] = {n: _round(_mean(x, "success_rate"), 2) for n, x in c.items()}
        out["falls_wide"] = _falls(wide)
    far = _load(folder / "far")
    if far is not None:
        c = _by_name(far)
        out["far_forward_per_cycle_m"] = {n: _round(_mean(x, "cycle_forward_distance"), 2)
                                          for n, x in c.items() if x["command"].get("vx")}
        out["far_yaw_per_cycle_deg"] = {n: _round(_mean(x, "cycle_yaw_deg"))
                                        for n, x in c.items() if x["command"].get("yaw_rate")}
        out["far_best_cycle_m"] = _round(max(_best_cycle(x) for x in c.values() if x["command"].get("vx")), 2)
        out["falls_far"] = {n: x["falls"] for n, x in c.items()}
    stands = sorted(folder.glob("stand-*"))
    if stands:
        reports = [r for r in (_load(s) for s in stands) if r is not None]
        out["stand_std_cm"] = [_round(100 * r["segments"][0]["height_std"], 2) for r in reports]
        out["stand_falls"] = [sum(r["segments"][0]["falls"] for r in reports),
                              sum(r["segments"][0]["trials"] for r in reports)]
    demo = _load(folder / "demo")
    if demo is not None:
        out["demo_falls"] = [demo["summary"]["falls"], demo["summary"]["trials"]]
        out["demo_switch_lag_s"] = [_round(demo["summary"]["switch_lag_s_mean"], 3),
                                    _round(demo["summary"]["switch_lag_s_max"], 3)]
    demo30 = _load(folder / "demo-30000")
    if demo30 is not None:
        out["demo_falls_more"] = [demo30["summary"]["falls"], demo30["summary"]["trials"]]
    roughs = [r for r in (_load(p) for p in sorted(folder.glob("rough-*"))) if r is not None]
    if roughs:
        falls = [_falls(r) for r in roughs]
        out["falls_rough"] = [sum(f[0] for f in falls), sum(f[1] for f in falls)]
    return out


def _cell(value: Any) -> str:
    if isinstance(value, dict):
        return ", ".join(f"{k} {_cell(v)}" for k, v in value.items())
    if isinstance(value, list):
        return " / ".join(_cell(v) for v in value)
    return str(value)


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("folders", nargs="+", type=Path)
    ap.add_argument("--json", action="store_true", help="print JSON instead of a markdown table")
    a = ap.parse_args()
    results = {str(f): summarize(f) for f in a.folders}
    if a.json:
        print(json.dumps(results if len(results) > 1 else next(iter(results.values())), indent=2))
        return
    keys = list(dict.fromkeys(k for r in results.values() for k in r))
    print("| number | " + " | ".join(results) + " |")
    print("|---|" + "---|" * len(results))
    for k in keys:
        print(f"| {k} | " + " | ".join(_cell(r.get(k, "–")) for r in results.values()) + " |")


if __name__ == "__main__":
    main()
