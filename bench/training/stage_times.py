"""Wall-clock and env steps of each recipe stage of a training run, from its TensorBoard events.

    python bench/training/stage_times.py logs/jump-aliengo/<run> [<resumed run> ...] [--recipe NAME] [--md]

A run resumed several times leaves one folder per piece: give them all (any order; an iteration logged twice keeps
its last piece's value). The recipe is read from the first folder's ``config.yaml`` (task, robot, recipe name) and
looked up among the declared ones; ``--recipe`` names another. Per stage it prints the iterations logged, env steps
(iterations x envs x steps per env), the compute time (the sum of rsl-rl's ``Perf/collection_time`` +
``Perf/learning_time`` over its iterations: the stage's wall-clock without the pauses between resumed pieces) and
seconds per iteration. A demonstration warm start runs before iteration 0 and is not in the events: time it from
the training's console output.

Each run folder's own ``stages.yaml`` (written by ``train.py`` after every stage segment it finishes: env steps and
wall-clock per segment) is the record of a piece that ran whole stages; this script adds up the pieces of a
training that stopped and resumed inside stages, which ``stages.yaml`` does not cover (where both exist they agree
to 10-20 s per stage: the wall-clock also counts the stage's env rebuild and checkpoint writes).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import yaml
from tensorboard.backend.event_processing.event_accumulator import EventAccumulator

from omninet_gym.registry import get_recipe


def iteration_times(runs: list[Path]) -> dict[int, float]:
    """Seconds of each logged iteration over the pieces of one training (later pieces win)."""
    per: dict[int, float] = {}
    for run in sorted(runs, key=lambda r: r.name):
        acc = EventAccumulator(str(run), size_guidance={"scalars": 0})
        acc.Reload()
        collect = {e.step: e.value for e in acc.Scalars("Perf/collection_time")}
        learn = {e.step: e.value for e in acc.Scalars("Perf/learning_time")}
        per.update({k: collect[k] + learn[k] for k in collect.keys() & learn.keys()})
    return per


def main() -> None:
    ap = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders of one training (its resumed pieces)")
    ap.add_argument("--recipe", default=None, help="recipe name (default: the one in the first run's config.yaml)")
    ap.add_argument("--md", action="store_true", help="print a markdown table")
    a = ap.parse_args()
    for run in a.runs:
        if not (run / "config.yaml").is_file():
            ap.error(f"{run} is not a run folder (no config.yaml)")
    train = yaml.safe_load((a.runs[0] / "config.yaml").read_text())["train"]
    recipe = get_recipe(train["task"], train["robot"], a.recipe or train.get("recipe"))
    samples = int(train["num_envs"]) * int(train["num_steps_per_env"])
    per = iteration_times(a.runs)
    if not per:
        ap.error("no Perf/collection_time and Perf/learning_time in these runs' events")
    starts = [s.start for s in recipe.stages] + [recipe.total]
    rows, total = [], 0.0
    for stage, lo, hi in zip(recipe.stages, starts[:-1], starts[1:]):
        its = [k for k in per if lo <= k < hi]
        secs = sum(per[k] for k in its)
        total += secs
        rows.append((stage.name, f"{lo}-{hi - 1}", len(its), len(its) * samples / 1e6, secs))
    missing = [k for k in range(recipe.total) if k not in per and k <= max(per)]
    if a.md:
        print("| stage | iterations | logged | env steps [M] | compute time | s / iteration |")
        print("|---|---|---|---|---|---|")
    for name, span, n, steps, secs in rows:
        rate = f"{secs / n:.2f}" if n else "-"
        clock = f"{int(secs // 3600)} h {int(secs % 3600 // 60):02d} min" if secs >= 3600 else f"{secs / 60:.1f} min"
        if a.md:
            print(f"| `{name}` | {span} | {n} | {steps:.1f} | {clock} | {rate} |")
        else:
            print(f"{name:16s} {span:>11s} {n:5d} its {steps:7.1f} M steps {clock:>12s} {rate:>6s} s/it")
    print(f"total: {sum(r[2] for r in rows)} iterations, {total / 3600:.2f} h of compute"
          + (f"; {len(missing)} iterations up to {max(per)} not logged" if missing else ""))


if __name__ == "__main__":
    main()
