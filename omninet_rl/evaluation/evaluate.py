"""Evaluation: K trials per command, the paper's jump metrics (Table III/IV), ``eval.json`` + ``eval.md`` + PNGs.

    python -m omninet_rl.evaluate --checkpoint latest                 # default command set, 5 trials each
    python -m omninet_rl.evaluate --policy exported/policy.onnx --trials 10 --out eval/run1
    python -m omninet_rl.evaluate --agent zero --trials 2 --duration 1  # smoke test without a policy

A trial is one robot of a batched env: it stands for ``settle_s`` with the stand command, then holds the command
for ``duration_s``; every jump (flight) it completes in that time is measured. Trials of command ``j`` use env seed
``seed + j`` (the K robots of that env draw different initial states and, with ``randomize``, different Table II
parameters), far from the training seeds (train.py uses seed 1 + rank). Per trial, each metric is the mean over its
jumps; the summary is the mean and sample std over trials (the paper's "mean (std)" of 5 experiments).

Metric definitions: :mod:`omninet_rl.evaluation.metrics`; the recorded arrays: :mod:`omninet_rl.evaluation.trace`; the
markdown report: :mod:`omninet_rl.evaluation.report`.
"""

from __future__ import annotations

import argparse
import dataclasses
import datetime
import json
import os
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

from omninet_robots import MOTORS

from omninet_gym import make_cfg
from omninet_gym.tasks.presets import make_eval_cfg
from omninet_rl.deploy.controller import SwitchCfg
from omninet_rl.deploy.policy import (
    Agent,
    PolicyError,
    find_shipped,
    load_agent,
    trained_ranges,
)
from omninet_rl.evaluation.commands import (
    DEFAULT_COMMANDS,
    SCRIPTS,
    CommandChecker,
    EvalCommand,
    default_ranges,
    load_script,
    parse_commands,
)
from omninet_rl.evaluation.metrics import (
    ALL_METRICS,
    METRIC_LABELS,
    summarize,
)
from omninet_rl.evaluation.report import fmt_summary, markdown_report
from omninet_rl.evaluation.scripts import evaluate_script, markdown_script_report
from omninet_rl.evaluation.trace import Trace
from omninet_rl.evaluation.trials import TRAINING_SEEDS_HINT, EvalCfg, nan_to_none, run_command
from omninet_rl.overrides.flags import add_config_args
from omninet_rl.viz import plots


def evaluate(agent: Agent, task: str = "jump", robot: str = "go2", commands: Sequence[EvalCommand] = DEFAULT_COMMANDS,
             cfg: EvalCfg | None = None, out_dir: str | os.PathLike | None = None, trot_agent: Agent | None = None,
             switch_cfg: SwitchCfg | None = None, verbose: bool = True) -> dict[str, Any]:
    """Run every command, write ``eval.json``, ``eval.md`` and PNGs into ``out_dir`` (if given); return the report."""
    cfg = cfg or EvalCfg()
    if cfg.trials < 1:
        raise ValueError(f"trials must be >= 1, got {cfg.trials}")
    if cfg.settle_s < 0:
        raise ValueError(f"settle must be >= 0 s, got {cfg.settle_s}")
    cc = make_cfg(task, robot).commands
    checker = CommandChecker(trained_ranges(agent, default_ranges(task, robot)), cc.jump_min_height, cc.stand_height)
    train_seed = (agent.info.get("network") or {}).get("train_seed") if agent.info else None
    seeds = [cfg.seed + j for j in range(len(commands))]
    if train_seed is not None and int(train_seed) in seeds:
        raise ValueError(f"evaluation seed {train_seed} equals the training seed; pick another --seed")
    out = Path(out_dir) if out_dir is not None else None
    if out is not None:
        out.mkdir(parents=True, exist_ok=True)
    report: dict[str, Any] = {
        "meta": {
            "policy": agent.name,
            "has_estimator": agent.has_estimator,
            "trot_policy": trot_agent.name if trot_agent is not None else None,
            "robot": robot,
            "task": task,
            "network": (agent.info or {}).get("network"),
            "eval": dataclasses.asdict(cfg),
            "env_seeds": seeds,
            "training_seed": train_seed,
            "training_seeds_note": TRAINING_SEEDS_HINT,
            "created": datetime.datetime.now().isoformat(timespec="seconds"),
            "metrics": {k: METRIC_LABELS[k] for k in ALL_METRICS},
            "definitions": "omninet_rl/evaluation/metrics.py (docs/notes/sources.md §S8)",
        },
        "commands": [],
    }
    for j, command in enumerate(commands):
        new_msgs = checker.outside(command.array())
        results, trace, facts = run_command(agent, command, task, robot, cfg, seeds[j], trot_agent, switch_cfg,
                                            checker)
        report["meta"].setdefault("facts", facts)
        entry = {
            "name": command.name,
            "command": dataclasses.asdict(command),
            "extrapolation": new_msgs,
            "summary": summarize([r["metrics"] for r in results]),
            "num_jumps": int(sum(r["num_jumps"] for r in results)),
            "num_success": int(sum(r["num_success"] for r in results)),
            "falls": int(sum(r["fell"] for r in results)),
            "trials": results,
        }
        report["commands"].append(entry)
        if out is not None and cfg.plots:
            entry["plots"] = _plots(trace, results, facts, command, out)
        if verbose:
            s = entry["summary"]
            print(f"[eval] {command.name:14s} jumps {entry['num_jumps']:3d}  success {fmt_summary(s['success_rate'])}  "
                  f"apex {fmt_summary(s['apex_height'])}  falls {entry['falls']}", flush=True)
    report = nan_to_none(report)
    if out is not None:
        (out / "eval.json").write_text(json.dumps(report, indent=2) + "\n")
        (out / "eval.md").write_text(markdown_report(report))
    return report


def _plots(trace: Trace, results: list[dict[str, Any]], facts: dict[str, Any], command: EvalCommand,
           out: Path) -> list[str]:
    """Height and joint PNGs of the first trial that jumped (else trial 0)."""
    idx = next((r["env"] for r in results if r["num_jumps"]), 0)
    tr = trace.env(idx)
    jumps = next((r["jumps"] for r in results if r["env"] == idx), [])
    written = []
    for kind, fn in (("height", plots.plot_height), ("joints", plots.plot_joints)):
        path = out / f"{command.name}_{kind}.png"
        fn(tr, facts["dt"], path, jumps=jumps, title=f"{command.name}, trial {idx}",
           torque_limits=facts["torque_limits"])
        written.append(path.name)
    return written



# -- CLI ----------------------------------------------------------------------------------------------------
def add_eval_args(p: argparse.ArgumentParser) -> None:
    """Evaluation flags shared with ``play.py --eval``."""
    d = EvalCfg()
    p.add_argument("--trials", type=int, default=d.trials, metavar="K", help=f"trials per command (default {d.trials})")
    p.add_argument("--duration", type=float, default=d.duration_s, metavar="S",
                   help=f"seconds each trial holds its command (default {d.duration_s:g})")
    p.add_argument("--settle", type=float, default=d.settle_s, metavar="S",
                   help=f"seconds of stand command before it (default {d.settle_s:g})")
    p.add_argument("--commands", default=None, metavar="LIST|FILE.json",
                   help="default set, comma-separated names of it "
                   f"({', '.join(c.name for c in DEFAULT_COMMANDS)}), or a JSON list of "
                   "{name, vx, vy, yaw_rate, height}")
    p.add_argument("--eval-seed", type=int, default=d.seed, metavar="S",
                   help=f"env seed of the first command, +1 per command (default {d.seed}; training uses 1 + rank)")
    p.add_argument("--no-randomize", action="store_true",
                   help="evaluate without the training domain randomisation (then all trials are identical)")
    p.add_argument("--terminations", default=d.terminations, choices=("paper", "authors"),
                   help="contacts that count as a fall: paper (trunk, hip, thigh, calf; default) or authors (no calf)")
    p.add_argument("--device", default=d.device, help="torch device of the env: cpu | cuda | cuda:<i> (default cpu)")
    p.add_argument("--motor", default=None, choices=MOTORS,
                   help="motor model of the evaluation env (default: the one the policy was trained on; unitree: the "
                        "vendor's torque-speed curve, the Go2's default; dcmotor: the pure motor line; ideal: full "
                        "torque at any speed)")
    p.add_argument("--no-plots", action="store_true", help="skip the PNGs")
    p.add_argument("--out", default=None, metavar="DIR", help="output folder (default eval/<task>-<robot>_<time>)")
    add_config_args(p, "env", make_eval_cfg("jump", "go2"), "evaluation env config (set on top of the flags above)")


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="python -m omninet_rl.evaluate", description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--checkpoint", default=None, metavar="PATH|latest", help="checkpoint file, run folder or latest")
    p.add_argument("--policy", default=None, metavar="X.onnx", help="exported ONNX policy (JSON beside it)")
    p.add_argument("--agent", default="trained", choices=("trained", "zero", "random"),
                   help="trained (default; shipped policy if no --checkpoint/--policy), zero or random")
    p.add_argument("--task", default="jump", choices=("jump", "trot"))
    p.add_argument("--robot", default="go2", choices=("go2", "aliengo"))
    p.add_argument("--terrain", default="flat", choices=("flat", "rough"))
    p.add_argument("--roughness", type=float, default=None, metavar="M",
                   help="peak-to-peak bump height [m] of --terrain rough (default 0.04)")
    p.add_argument("--controller", action="store_true", help="run the trials through the switching controller")
    p.add_argument("--trot-policy", default=None, metavar="X.onnx",
                   help="trot policy for --controller (default: the robot's shipped one)")
    p.add_argument("--trot-checkpoint", default=None, metavar="PATH|latest", help="trot checkpoint for --controller")
    p.add_argument("--log-root", default="logs", metavar="DIR", help="where --checkpoint latest looks (logs)")
    p.add_argument("--script", default=None, metavar="NAME|FILE.json",
                   help="score a timed command script instead of --commands (built-in: "
                        f"{', '.join(SCRIPTS)}; omninet_rl.evaluation.scripts): K trials of the whole sequence")
    add_eval_args(p)
    # the names mjlab / Isaac Lab users type: --seed = --eval-seed, --num-envs = --trials (one robot per trial)
    p.add_argument("--seed", dest="eval_seed", type=int, default=argparse.SUPPRESS, help="same as --eval-seed")
    p.add_argument("--num-envs", dest="trials", type=int, default=argparse.SUPPRESS,
                   help="same as --trials (each trial is one robot of the batched env)")
    return p


def default_out(task: str, robot: str) -> Path:
    return Path("eval") / f"{task}-{robot}_{datetime.datetime.now().strftime('%Y-%m-%d_%H-%M-%S')}"


def main(argv: list[str] | None = None) -> int:
    """CLI entry point."""
    args = build_parser().parse_args(argv)
    try:
        commands = parse_commands(args.commands)
        agent = load_agent(args.agent, robot=args.robot, task=args.task, checkpoint=args.checkpoint,
                           policy=args.policy, log_root=args.log_root)
        trot = None
        if args.trot_policy or args.trot_checkpoint:
            trot = load_agent("trained", robot=args.robot, task="trot", checkpoint=args.trot_checkpoint,
                              policy=args.trot_policy, log_root=args.log_root)
        elif args.controller and args.agent == "trained" and find_shipped(args.robot, "trot") is not None:
            trot = load_agent("trained", robot=args.robot, task="trot")  # as play.py: the shipped trot partner
        cfg = EvalCfg.from_args(args)
        out = Path(args.out) if args.out else default_out(args.task, args.robot)
        if args.script is not None:
            return _score_script(args.script, agent, args, cfg, out, trot)
        evaluate(agent, args.task, args.robot, commands, cfg, out, trot_agent=trot)
    except (PolicyError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"[eval] wrote {out / 'eval.json'} and {out / 'eval.md'}")
    return 0


def _score_script(name: str, agent: Agent, args: argparse.Namespace, cfg: EvalCfg, out: Path,
                  trot: Agent | None) -> int:
    report = evaluate_script(agent, load_script(name), args.task, args.robot, cfg, cfg.seed, trot_agent=trot)
    report["meta"] = {"script": name, "policy": agent.name, "trot_policy": trot.name if trot else None,
                      "eval": dataclasses.asdict(cfg), "env_seed": cfg.seed}
    out.mkdir(parents=True, exist_ok=True)
    text = markdown_script_report(name, report)
    (out / "script.json").write_text(json.dumps(nan_to_none(report), indent=2) + "\n")
    (out / "script.md").write_text(text)
    print(text + f"[eval] wrote {out / 'script.json'} and {out / 'script.md'}")
    return 0


__all__ = ["add_eval_args", "build_parser", "default_out", "evaluate", "main"]
