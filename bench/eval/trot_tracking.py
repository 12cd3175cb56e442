"""Velocity tracking of a trot policy: mean achieved body velocity per command (after 1 s), and falls.

    python bench/eval/trot_tracking.py CHECKPOINT|POLICY.onnx [--num-envs 64] [--seconds 4] [--seed 123] [--motor ideal]

Runs the training env (randomisation on) with the command held fixed; prints one line per command.
"""

from __future__ import annotations

import argparse
import dataclasses

import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.env import single_threaded

COMMANDS = ([0.0, 0.0, 0.0], [0.5, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.4, 0.0], [0.0, 0.0, 0.6], [-0.2, 0.0, 0.0])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("policy", help="checkpoint (model_<it>.pt) or exported ONNX with its JSON")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--seconds", type=float, default=4.0)
    ap.add_argument("--seed", type=int, default=123)
    ap.add_argument("--motor", default=None, choices=("unitree", "dcmotor", "ideal"),
                    help="motor model of the env (default: the robot's)")
    ap.add_argument("--robot", default="go2", choices=("go2", "aliengo"))
    a = ap.parse_args()
    from omninet_rl.deploy.policy import load_agent

    agent = load_agent("trained", robot=a.robot, task="trot", checkpoint=None if a.policy.endswith(".onnx") else a.policy,
                       policy=a.policy if a.policy.endswith(".onnx") else None)
    cfg = make_cfg("trot", a.robot)  # the training env, but every episode starts standing (no landing starts)
    cfg.randomization = dataclasses.replace(cfg.randomization, landing_start_fraction=0.0)
    env = make_env("trot", a.robot, num_envs=a.num_envs, seed=a.seed, cfg=cfg, estimator_xy="window", motor=a.motor)
    steps = round(a.seconds / env.step_dt)

    @single_threaded
    def run(cmd: list[float]) -> None:
        env.reset()
        v, falls = [], 0
        for t in range(steps):
            env.set_commands(torch.tensor([*cmd, env.cfg.commands.stand_height]))
            obs = env.get_observations()
            actions, _ = agent(obs["policy"].numpy(), obs["history"].numpy())
            _, _, term, _, _ = env.step(torch.as_tensor(actions))
            falls += int(term.sum())
            if t * env.step_dt >= 1.0:
                s = env.state
                v.append(torch.cat([s.base_lin_vel_b[:, :2], s.base_ang_vel_b[:, 2:3]], -1))
        m = torch.stack(v).mean((0, 1)).tolist()
        main_axis = max(range(3), key=lambda i: abs(cmd[i]))
        ratio = f"  ({m[main_axis] / cmd[main_axis]:.0%} of the command)" if abs(cmd[main_axis]) > 0 else ""
        print(f"command vx {cmd[0]:+.2f} vy {cmd[1]:+.2f} yaw {cmd[2]:+.2f} -> achieved vx {m[0]:+.2f} vy {m[1]:+.2f} "
              f"yaw {m[2]:+.2f}  falls {falls}/{a.num_envs}{ratio}", flush=True)

    for c in COMMANDS:
        run(c)
    env.close()


if __name__ == "__main__":
    main()
