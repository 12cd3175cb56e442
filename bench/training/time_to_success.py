"""Learning curves against wall-clock: evaluate every checkpoint of training runs, report the time to a success.

    python bench/training/time_to_success.py logs/jump-aliengo/<run A> logs/jump-aliengo/<run B> --robot aliengo \
        --height 0.50 --trials 20 --threshold 0.8 --out docs/img/time_to_success.png

Every ``model_<it>.pt`` of each run is scored by ``omninet_rl.evaluate`` on one in-place command (``--height``,
seeds 10000+, training randomisation on, the authors' termination set), as the evaluation of the shipped policies
is. The x axis is wall-clock seconds since the run's first iteration began (TensorBoard event times, so the
critic warm-up, rollouts, updates and checkpoint writes are all in it). Besides the evaluated success, the plot
shows the training-time success rate, the apex error and the episode length from the run's TensorBoard events.
The time to ``--threshold`` is the wall-clock of the first checkpoint whose trial-mean success reaches it.
Method-level options (fewer PPO epochs, ...) are kept only if they reach the same success sooner
(docs/notes/benchmarks.md).
"""

from __future__ import annotations

import argparse
import json
import re
from pathlib import Path
from typing import Any

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from omninet_rl.deploy.policy import load_agent
from omninet_rl.evaluation import EvalCfg, evaluate
from omninet_rl.evaluation.commands import EvalCommand

TB_PANELS = (("Jump/success_rate", "training success rate"), ("Jump/apex_error", "apex error at touch-down [m]"),
             ("Train/mean_episode_length", "episode length [steps]"))


def wall_clock(run: Path) -> tuple[dict[int, float], dict[str, list[tuple[float, float]]]]:
    """Seconds since the first iteration began, by iteration (the end of it), and the panels' series over it."""
    acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
    acc.Reload()
    tags = acc.Tags()["scalars"]
    ref = acc.Scalars("Train/mean_reward" if "Train/mean_reward" in tags else tags[0])
    first = ref[0]
    first_it = 0.0
    for tag in ("Perf/collection_time", "Perf/learning_time"):
        if tag in tags:
            first_it += acc.Scalars(tag)[0].value
    t0 = first.wall_time - first_it
    at = {e.step: e.wall_time - t0 for e in ref}
    series = {tag: [(e.wall_time - t0, e.value) for e in acc.Scalars(tag)] for tag, _ in TB_PANELS if tag in tags}
    return at, series


def checkpoints(run: Path) -> list[tuple[int, Path]]:
    """(iteration, path) of every ``model_<it>.pt`` in ``run``, by iteration."""
    found = [(int(m.group(1)), p) for p in run.glob("model_*.pt") if (m := re.fullmatch(r"model_(\d+)\.pt", p.name))]
    return sorted(found)


def chain(spec: str) -> list[Path]:
    """Run folders of one training chain: ``A`` or ``A+B+...`` (B resumed from A's last checkpoint)."""
    return [Path(p) for p in spec.split("+")]


def chain_clock(runs: list[Path]) -> tuple[dict[int, float], dict[str, list[tuple[float, float]]], list[tuple[int, Path]]]:
    """:func:`wall_clock` and :func:`checkpoints` over a chain of resumed runs, each run's clock continuing from
    the end of the one before."""
    at: dict[int, float] = {}
    series: dict[str, list[tuple[float, float]]] = {}
    ckpts: dict[int, Path] = {}
    offset = 0.0
    for run in runs:
        a, s = wall_clock(run)
        at.update({i: t + offset for i, t in a.items()})
        for tag, pts in s.items():
            series.setdefault(tag, []).extend((t + offset, v) for t, v in pts)
        for it, path in checkpoints(run):
            ckpts.setdefault(it, path)  # a resumed run's first checkpoint repeats the last one of the run before
        offset = max(at.values(), default=offset)
    return at, series, sorted(ckpts.items())


def score_run(runs: list[Path], robot: str, command: EvalCommand, trials: int, every: int) -> list[dict[str, Any]]:
    """Evaluation of a chain's checkpoints (every ``every``-th): iteration, wall-clock, success, apex, falls."""
    at, _, ckpts = chain_clock(runs)
    rows = []
    for k, (it, path) in enumerate(ckpts):
        if k % every:
            continue
        agent = load_agent("trained", robot=robot, task="jump", checkpoint=str(path))
        cfg = EvalCfg(trials=trials, terminations="authors", plots=False)
        entry = evaluate(agent, "jump", robot, [command], cfg, None, verbose=False)["commands"][0]
        s = entry["summary"]
        t = at[max((i for i in at if i <= it), default=min(at))]  # the last logged iteration at or before it
        rows.append({"iteration": it, "wall_s": round(t, 1), "success": s["success_rate"]["mean"],
                     "jump_success": entry["num_success"] / max(entry["num_jumps"], 1),
                     "apex": s["apex_height"]["mean"], "falls": entry["falls"]})
        print(f"{path.parent.name} it {it:5d}  {t / 60:6.1f} min  success {rows[-1]['success']:.2f}  "
              f"jumps {entry['num_success']}/{entry['num_jumps']}  falls {entry['falls']}", flush=True)
    return rows


def time_to(rows: list[dict[str, Any]], threshold: float) -> float | None:
    """Wall-clock [s] of the first evaluated checkpoint with trial-mean success >= threshold."""
    return next((r["wall_s"] for r in rows if r["success"] is not None and r["success"] >= threshold), None)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("runs", nargs="+", help="training run folders (logs/<task>-<robot>/<run>); A+B for a run B "
                    "resumed from A (one curve, B's clock continuing A's)")
    ap.add_argument("--robot", default="go2")
    ap.add_argument("--height", type=float, default=0.50, help="in-place command height [m] (default 0.50)")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--every", type=int, default=1, help="evaluate every k-th checkpoint (default all)")
    ap.add_argument("--threshold", type=float, default=0.8)
    ap.add_argument("--out", type=Path, required=True, help="PNG; the numbers go beside it as .json")
    a = ap.parse_args()
    command = EvalCommand(f"up-{a.height:.2f}", height=a.height)
    results = {}
    fig, axes = plt.subplots(1, 1 + len(TB_PANELS), figsize=(4.6 * (1 + len(TB_PANELS)), 3.8))
    for spec in a.runs:
        runs = chain(spec)
        name = runs[0].name
        rows = score_run(runs, a.robot, command, a.trials, a.every)
        _, series, _ = chain_clock(runs)
        results[name] = {"runs": [str(r) for r in runs], "checkpoints": rows,
                         "time_to_threshold_s": time_to(rows, a.threshold)}
        axes[0].plot([r["wall_s"] / 60 for r in rows], [r["success"] for r in rows], "o-", label=name)
        for ax, (tag, _) in zip(axes[1:], TB_PANELS):
            pts = series.get(tag, [])
            ax.plot([t / 60 for t, _ in pts], [v for _, v in pts], label=name)
    axes[0].axhline(a.threshold, color="grey", ls=":")
    axes[0].set_title(f"evaluated success at {a.height:.2f} m ({a.trials} trials)")
    for ax, (_, title) in zip(axes[1:], TB_PANELS):
        ax.set_title(title)
    for ax in axes:
        ax.set_xlabel("wall-clock [min]")
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.tight_layout()
    a.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(a.out, dpi=90)
    a.out.with_suffix(".json").write_text(json.dumps(results, indent=2) + "\n")
    print(f"| run | time to success >= {a.threshold:.2f} at {a.height:.2f} m |")
    print("|---|---|")
    for name, r in results.items():
        t = r["time_to_threshold_s"]
        print(f"| {name} | {'not reached' if t is None else f'{t / 60:.1f} min'} |")
    print(f"wrote {a.out} and {a.out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
