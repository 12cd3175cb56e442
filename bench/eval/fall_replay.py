"""Replay the trials of an evaluation that fell, and print how each robot went down.

    python bench/eval/fall_replay.py --policy X.onnx eval/<out>/omni/eval.json [more eval.json ...]

Each fallen trial is rerun from its env seed with the evaluation's settings (``meta.eval`` of the eval.json: trials,
randomisation, terrain, terminations, settling time) and its command schedule (the stand command for the settling
time, then the trial's command). Printed per trial: the spawn (base height, linear and angular velocity, joint
angles), then every ``--every`` steps the base height [m], roll and pitch [rad] and the feet on the ground (x: in
contact, feet in the policy's leg order), up to the step the robot's episode terminates. A fall during the settling
time is a failed recovery from the spawn, not a failed jump. Command-file evaluations only (not ``--script`` runs,
not ``--controller`` runs).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
from pathlib import Path
from typing import Any

import numpy as np

from omninet_rl.deploy.policy import load_onnx
from omninet_rl.evaluation.commands import EvalCommand
from omninet_rl.evaluation.trials import EvalCfg, open_trials


def fallen_trials(report: dict[str, Any]) -> list[tuple[dict[str, Any], dict[str, Any]]]:
    """(command entry, trial entry) of every trial of ``report`` that fell."""
    return [(c, t) for c in report["commands"] for t in c["trials"] if t["fell"]]


def eval_cfg(report: dict[str, Any]) -> EvalCfg:
    """The ``EvalCfg`` an eval.json was measured with (its fields that ``EvalCfg`` knows).

    Raises:
        SystemExit: the report is not a command-file evaluation without the controller.
    """
    if "commands" not in report or "eval" not in report.get("meta", {}):
        raise SystemExit("fall_replay: not a command-file eval.json of `python -m omninet_rl.evaluate --commands`")
    saved = report["meta"]["eval"]
    if saved.get("controller"):
        raise SystemExit("fall_replay: a --controller evaluation needs its trot policy; replay command-file runs only")
    names = {f.name for f in dataclasses.fields(EvalCfg)}
    return EvalCfg(**{k: v for k, v in saved.items() if k in names})


def replay(agent: Any, report: dict[str, Any], command: dict[str, Any], trial: dict[str, Any], every: int) -> None:
    """Rerun one trial's env and print its robot's way down (module docstring)."""
    cfg = eval_cfg(report)
    task, robot = report["meta"]["task"], report["meta"]["robot"]
    seed, i = int(trial["env_seed"]), int(trial["env"])
    env, loop = open_trials(agent, task, robot, cfg, seed)
    try:
        settle = int(report["meta"]["facts"]["settle_steps"])
        stand = env.commands.cfg.stand_height
        cmd = EvalCommand(**command["command"]).array()
        s = env.state
        print(f"{command['name']} seed {seed} robot {i} (fell at step {trial['steps']}): spawn z "
              f"{float(s.base_height[i]):.3f} m, v {np.round(s.base_lin_vel_w[i].numpy(), 2)} m/s, "
              f"w {np.round(s.base_ang_vel_b[i].numpy(), 2)} rad/s\n  joints {np.round(s.joint_pos[i].numpy(), 2)}")
        rows = []
        for k in range(int(trial["steps"]) + 2):
            now = np.tile([0.0, 0.0, 0.0, stand] if k < settle else cmd, (env.num_envs, 1))
            _, _, term, _, _ = env.step(loop.act(now).actions)
            s = env.state
            done = bool(term[i])
            if done:  # the state is the next episode's already
                rows.append(f"{k}:FELL")
                break
            if k % every == 0:
                feet = "".join("x" if c else "." for c in env.jump.contact[i].tolist())
                rows.append(f"{k}:{float(s.base_height[i]):.2f}/{float(s.roll[i]):+.2f}/{float(s.pitch[i]):+.2f}/{feet}")
        print("  step:z/roll/pitch/feet  " + "  ".join(rows))
    finally:
        env.close()


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("reports", nargs="+", type=Path, help="eval.json files of `python -m omninet_rl.evaluate`")
    p.add_argument("--policy", required=True, help="the exported policy (.onnx) the evaluation ran")
    p.add_argument("--every", type=int, default=3, help="print every N steps (default 3)")
    args = p.parse_args()
    agent = load_onnx(args.policy)
    for path in args.reports:
        report = json.loads(path.read_text())
        eval_cfg(report)  # refuse what cannot be replayed before any env is built
        falls = fallen_trials(report)
        print(f"{path}: {len(falls)} fallen trial(s)")
        for command, trial in falls:
            replay(agent, report, command, trial, args.every)


if __name__ == "__main__":
    main()
