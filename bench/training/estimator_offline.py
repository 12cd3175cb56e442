"""How well the jump policy's height estimator could fit its own data: an offline refit on recorded rollouts.

    python bench/training/estimator_offline.py --checkpoint checkpoints/go2_jump_athletic_s1_3549.pt
    python bench/training/estimator_offline.py --checkpoint <run>/model_3549.pt --lr 1e-3 --steps 2000 --json out.json

Runs the policy (the evaluation's env: domain randomisation on, the authors' terminations, the estimate's (x, y)
frame the policy was trained with) on every command of a command file, records the normalised 920-D history, the
ground truth and the policy's own estimate at every step after the 0.6 s settle, on training-side env seeds
(``--train-seed``, default 20000+) and on the evaluation's seeds (10000+) for testing. Then it trains a copy of
the policy's own estimator on L_reg (paper eq. 4) alone at a fixed Adam learning rate, in mini-batches of an
online update's size (6144 = 1024 envs x 24 steps / 4), and prints the base-height RMSE over the flight steps (all
four feet off the ground) of the test rollouts every 250 steps. 20 such steps are one PPO iteration's worth of
estimator updates (5 epochs x 4 mini-batches). ``--scratch`` fits a freshly initialised estimator instead.

The policy stays as it is, so the data do not drift: the gap between the policy's own error and the refit's says
how much of the online estimator's error is not in its inputs (docs/notes/training.md, "Why the height estimate
stays at 2-3 cm in flight").
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

from omninet_rl.deploy.policy import TorchAgent, load_agent
from omninet_rl.evaluation.commands import parse_commands
from omninet_rl.evaluation.rollout import rollout
from omninet_rl.evaluation.trace import Trace
from omninet_rl.evaluation.trials import EvalCfg, open_trials
from omninet_rl.modules.estimator import regression_loss

HERE = Path(__file__).resolve().parent
BATCH = 6144


def record(agent, robot: str, cmd_file: str, trials: int, seed0: int) -> dict[str, np.ndarray]:
    """Normalised history (float16), target, estimate and flight flag of every watched step, all commands."""
    frame = agent.info.get("estimate_xy_frame", "spawn")
    cfg = EvalCfg(trials=trials, terminations="authors", plots=False, env_fields={"observations.estimator_xy": frame})
    rows: dict[str, list[np.ndarray]] = {"history": [], "target": [], "estimate": [], "flight": []}
    for j, command in enumerate(parse_commands(cmd_file)):
        record_command(agent, robot, command, cfg, seed0 + j, rows)
    return {k: np.concatenate(v) for k, v in rows.items()}


def record_command(agent, robot: str, command, cfg: EvalCfg, seed: int, rows: dict[str, list[np.ndarray]]) -> None:
    """Append the steps after settling of ``cfg.trials`` robots on one command; a robot that falls stops counting."""
    norm = agent.module.history_normalizer
    env, loop = open_trials(agent, "jump", robot, cfg, seed)
    try:
        settle = round(cfg.settle_s / env.step_dt)
        steps = settle + round(cfg.duration_s / env.step_dt)
        stand = np.tile(np.array([0.0, 0.0, 0.0, env.cfg.commands.stand_height]), (cfg.trials, 1))
        user = np.tile(command.array(), (cfg.trials, 1))
        watched = np.ones(cfg.trials, bool)

        def before(k: int, decision, _cmd) -> None:
            if k < settle:
                return
            obs = env.get_observations()
            with torch.inference_mode():
                rows["history"].append(norm(obs["history"].float())[watched].numpy().astype(np.float16))
            rows["target"].append(obs["estimator_target"][watched].cpu().numpy())
            rows["estimate"].append(np.asarray(decision.estimates)[watched])
            rows["flight"].append((~env.jump.contact.any(-1)).cpu().numpy()[watched])

        def done(ids: np.ndarray, _terminated: np.ndarray) -> None:
            watched[ids] = False

        rollout(env, loop, lambda k: stand if k < settle else user, steps, Trace(cfg.trials, env.step_dt),
                keep_going=True, before_step=before, on_done=done)
    finally:
        env.close()


def flight_rmse(estimate: torch.Tensor, target: torch.Tensor, flight: torch.Tensor) -> float:
    """Base-height RMSE [cm] over the flight steps."""
    e = (estimate[:, 0] - target[:, 0])[flight]
    return float(torch.sqrt((e**2).mean())) * 100


def main() -> None:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--checkpoint", required=True, help="a training checkpoint of a jump policy")
    p.add_argument("--robot", default="go2")
    p.add_argument("--commands", default=str(HERE.parent / "eval_commands_omni.json"), help="a command file")
    p.add_argument("--train-trials", type=int, default=40)
    p.add_argument("--test-trials", type=int, default=10)
    p.add_argument("--train-seed", type=int, default=20_000)
    p.add_argument("--test-seed", type=int, default=10_000)
    p.add_argument("--lr", type=float, default=3e-4)
    p.add_argument("--steps", type=int, default=3000)
    p.add_argument("--scratch", action="store_true", help="fit a freshly initialised estimator")
    p.add_argument("--json", type=Path, default=None, help="also write the curve as JSON")
    args = p.parse_args()
    torch.manual_seed(0)

    agent = load_agent("trained", robot=args.robot, task="jump", checkpoint=args.checkpoint)
    if not isinstance(agent, TorchAgent):
        raise SystemExit(f"{args.checkpoint}: not a training checkpoint with an estimator")
    train = record(agent, args.robot, args.commands, args.train_trials, args.train_seed)
    test = record(agent, args.robot, args.commands, args.test_trials, args.test_seed)
    x, y = torch.tensor(train["history"].astype(np.float32)), torch.tensor(train["target"])
    xt, yt, ft = (torch.tensor(test["history"].astype(np.float32)), torch.tensor(test["target"]),
                  torch.tensor(test["flight"]))
    own = flight_rmse(torch.tensor(test["estimate"]), yt, ft)
    print(f"{len(x)} training and {len(xt)} test steps ({ft.float().mean():.0%} of them in flight); the policy's "
          f"own estimate: {own:.2f} cm RMSE in flight", flush=True)

    net = agent.module.estimator
    if args.scratch:
        for m in net.modules():
            if isinstance(m, torch.nn.Linear):
                m.reset_parameters()
    net.train()
    for q in net.parameters():
        q.requires_grad_(True)
    opt = torch.optim.Adam(net.parameters(), args.lr)
    curve = []
    for step in range(args.steps + 1):
        if step % 250 == 0:
            with torch.no_grad():
                r = flight_rmse(net(xt), yt, ft)
            curve.append({"step": step, "iterations": step / 20, "flight_rmse_cm": r})
            print(f"step {step:5d} ({step / 20:4.0f} iterations' updates): {r:.2f} cm", flush=True)
        if step == args.steps:
            break
        b = torch.randint(0, len(x), (BATCH,))
        loss, _ = regression_loss(net(x[b]), y[b])
        opt.zero_grad()
        loss.backward()
        opt.step()
    if args.json is not None:
        args.json.write_text(json.dumps({"checkpoint": str(args.checkpoint), "lr": args.lr, "scratch": args.scratch,
                                         "own_flight_rmse_cm": own, "curve": curve}, indent=1))


if __name__ == "__main__":
    main()
