"""Evaluation: K trials per command, the paper's jump metrics (Table III/IV), timed command scripts and the
reports (``python -m omninet_rl.evaluate``).

* ``commands`` — the named command sets, ``--commands`` parsing, the trained-range check.
* ``trials`` — the evaluation's settings and env, one command's K trials.
* ``rollout`` / ``trace`` — the control loop shared with ``play.py``, and what it records.
* ``metrics`` / ``report`` — per-jump and per-trial metrics, the markdown report.
* ``scripts`` — scoring a timed command script; ``headlines`` — the shipped policies' headline numbers.
* ``evaluate`` — the whole evaluation and its command line.
"""

from omninet_rl.evaluation.commands import DEFAULT_COMMANDS, CommandChecker, EvalCommand, default_ranges, parse_commands
from omninet_rl.evaluation.evaluate import add_eval_args, build_parser, default_out, evaluate, main
from omninet_rl.evaluation.metrics import (
    ALL_METRICS,
    METRIC_LABELS,
    JumpRecord,
    find_jumps,
    leg_length,
    summarize,
    torque_limits,
    trial_metrics,
)
from omninet_rl.evaluation.report import markdown_report
from omninet_rl.evaluation.trace import Trace
from omninet_rl.evaluation.trials import EvalCfg, eval_env_cfg, open_trials, run_command

__all__ = [
    "ALL_METRICS",
    "DEFAULT_COMMANDS",
    "METRIC_LABELS",
    "CommandChecker",
    "EvalCfg",
    "EvalCommand",
    "JumpRecord",
    "Trace",
    "add_eval_args",
    "build_parser",
    "default_out",
    "default_ranges",
    "eval_env_cfg",
    "evaluate",
    "find_jumps",
    "leg_length",
    "main",
    "markdown_report",
    "open_trials",
    "parse_commands",
    "run_command",
    "summarize",
    "torque_limits",
    "trial_metrics",
]
