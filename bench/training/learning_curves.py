"""Learning curves of training runs (TensorBoard events) as one PNG, plus the last values as a table.

    python bench/training/learning_curves.py logs/jump-go2/<run> [<run> ...] --out docs/img/curves.png [--md]
                                    [--x steps|hours] [--chain] [--csv DIR]

Plots, per run, against env steps (or wall-clock hours since the run's first iteration; with ``--chain`` the runs
are consecutive parts of one training, a resume each, drawn one after the other as one curve): mean reward, episode length, jump success rate, apex at touch-down,
aerial time, lin-vel and yaw-rate tracking, the take-off assist (omni stage), estimator loss and action std.
``--csv DIR`` keeps those series as one small CSV per run; a CSV given in place of a run folder is read back, so a
long training's curve can be drawn after its run folders are gone (``docs/notes/results/curves/``).
"""

from __future__ import annotations

import argparse
import csv
from pathlib import Path

import matplotlib
import yaml

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

PANELS: tuple[tuple[str, str], ...] = (
    ("Train/mean_reward", "mean episode return"),
    ("Train/mean_episode_length", "episode length [steps]"),
    ("Jump/success_rate", "success rate at touch-down"),
    ("Jump/apex", "apex at touch-down [m]"),
    ("Jump/aerial_time", "aerial time [s]"),
    ("Episode_Reward/lin_vel_tracking", "lin-vel tracking reward"),
    ("Episode_Reward/ang_vel_tracking", "yaw-rate tracking reward"),
    ("Curriculum/takeoff_assist", "take-off assist fraction"),
    ("Loss/estimator", "estimator loss L_reg"),
    ("Policy/mean_std", "action std"),
)


def load(run: Path) -> dict[str, list[tuple[int, float, float]]]:
    """All scalar series of a run folder (or of a ``--csv`` file written earlier), by tag: (iteration, value,
    wall time [s])."""
    if run.suffix == ".csv":
        series: dict[str, list[tuple[int, float, float]]] = {}
        with run.open(newline="") as f:
            for row in csv.DictReader(f):
                step, wall = int(row.pop("iteration")), float(row.pop("wall_time"))
                for tag, value in row.items():
                    if value:
                        series.setdefault(tag, []).append((step, float(value), wall))
        return series
    acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
    acc.Reload()
    return {tag: [(e.step, e.value, e.wall_time) for e in acc.Scalars(tag)] for tag in acc.Tags()["scalars"]}


def _find(series: dict[str, list[tuple[int, float, float]]], tag: str) -> list[tuple[int, float, float]]:
    if tag in series:
        return series[tag]
    short = tag.split("/")[-1]
    for k, v in series.items():  # rsl-rl's tag names vary slightly between versions
        if k.endswith(short):
            return v
    return []


def _steps_per_iteration(run: Path) -> int:
    """num_envs x num_steps_per_env of a run folder's config.yaml (1024 x 24 without one)."""
    try:
        train = yaml.safe_load((run / "config.yaml").read_text())["train"]
        return int(train["num_envs"]) * int(train["num_steps_per_env"])
    except (OSError, KeyError, TypeError, ValueError, yaml.YAMLError):
        return 1024 * 24


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", type=Path)
    ap.add_argument("--out", type=Path, required=True)
    ap.add_argument("--steps-per-iteration", type=int, default=None,
                    help="env steps per iteration (x axis; default: from each run's config.yaml, else 1024 x 24)")
    ap.add_argument("--md", action="store_true", help="print the last values as a markdown table")
    ap.add_argument("--x", choices=("steps", "hours"), default="steps", help="x axis: env steps or wall-clock hours")
    ap.add_argument("--chain", action="store_true", help="the runs are consecutive parts (resumes) of one training")
    ap.add_argument("--label", default=None,
                    help="legend entry of a --chain (default: the first part's name); without --chain each run is "
                         "labelled by its folder name")
    ap.add_argument("--csv", type=Path, default=None, metavar="DIR",
                    help="also write each run's plotted series as a small DIR/<run>.csv (iteration, wall_time, one column per "
                         "plotted tag), which later calls take in place of the run folder: curves outlive the runs")
    a = ap.parse_args()
    data = {r.name: load(r) for r in a.runs}
    per_it = {r.name: a.steps_per_iteration or _steps_per_iteration(r) for r in a.runs}
    offset: dict[str, float] = {}  # hours before each run's start (--chain: the earlier parts' durations)
    total = 0.0
    for name, series in data.items():
        times = [w for pts in series.values() for _, _, w in pts]
        offset[name] = total if a.chain else 0.0
        if times:
            total += (max(times) - min(times)) / 3600.0
    t0 = {name: min((w for pts in s.values() for _, _, w in pts), default=0.0) for name, s in data.items()}
    fig, axes = plt.subplots(2, (len(PANELS) + 1) // 2, figsize=(4.5 * ((len(PANELS) + 1) // 2), 7))
    for ax, (tag, title) in zip(axes.flat, PANELS):
        labelled = False
        for name, series in data.items():
            pts = _find(series, tag)
            if not pts:
                continue
            label = name
            if a.chain:  # one training: one legend entry
                label = "_nolegend_" if labelled else (a.label or name)
                labelled = True
            if a.x == "hours":
                xs = [offset[name] + (w - t0[name]) / 3600.0 for _, _, w in pts]
            else:
                xs = [s * per_it[name] / 1e6 for s, _, _ in pts]
            ax.plot(xs, [v for _, v, _ in pts], label=label, color="C0" if a.chain else None)
        ax.set_title(title)
        ax.set_xlabel("wall-clock [h]" if a.x == "hours" else "env steps [M]")
        ax.grid(alpha=0.3)
    axes.flat[0].legend(fontsize=7)
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=90)
    print(f"wrote {a.out}")
    if a.csv is not None:
        a.csv.mkdir(parents=True, exist_ok=True)
        for name, series in data.items():
            path = a.csv / f"{Path(name).stem}.csv"
            rows: dict[int, dict[str, str]] = {}
            for tag, _ in PANELS:
                for step, value, wall in _find(series, tag):
                    rows.setdefault(step, {"iteration": str(step), "wall_time": f"{wall:.1f}"})[tag] = f"{value:.5g}"
            with path.open("w", newline="") as f:
                out = csv.DictWriter(f, fieldnames=["iteration", "wall_time", *(t for t, _ in PANELS)])
                out.writeheader()
                out.writerows(rows[k] for k in sorted(rows))
            print(f"wrote {path}")
    if a.md:
        print("| run | iterations | " + " | ".join(t for _, t in PANELS) + " |")
        print("|---|---|" + "---|" * len(PANELS))
        for name, series in data.items():
            last = []
            for tag, _ in PANELS:
                pts = _find(series, tag)
                last.append(f"{pts[-1][1]:.3g}" if pts else "–")
            its = max((p[-1][0] for t, p in series.items() if p and not t.endswith("/time")), default=0)
            print(f"| {name} | {its} | " + " | ".join(last) + " |")


if __name__ == "__main__":
    main()
