"""Time the OmniNet learning phase (one ``EstimatorPPO.update()``) at the paper's sizes, fp32 and bf16.

    python bench/speed/update_time.py                          # 4096 envs x 24 steps, fp32 + bf16, 3 repeats
    python bench/speed/update_time.py --json bench_update.json # also write the numbers as JSON ("-" for stdout)
    python bench/speed/update_time.py --env real --num-envs 1024 --precision bf16   # whole-iteration split on the real env

``--env synthetic`` (default) fills the rollout storage with random observations of the real shapes, so only
the learner is timed (networks 920->[258,128]->10, actor 56->[512,256,128]->12, critic 243->[512,256,128]->1,
5 epochs x 4 mini-batches). ``--env real`` steps the MuJoCo env and also reports the per-iteration split:
simulation (env.step), inference (policy act + storage) and update. On a shared 2-core machine run it when
the machine is quiet; the JSON records the load average before and after.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")  # the same default as train.py

import argparse
import contextlib
import io
import json
import platform
import statistics
import time
from pathlib import Path
from typing import Any

import torch
from tensordict import TensorDict

from omninet_rl.config import TrainCfg, make_train_cfg

GROUP_DIMS = {"policy": 46, "history": 920, "estimator_target": 10, "height_scan": 187}


class SyntheticEnv:
    """Random observations of the real group shapes; rewards and dones random; no physics."""

    def __init__(self, num_envs: int, device: str, seed: int = 0) -> None:
        self.num_envs, self.num_actions, self.max_episode_length, self.step_dt = num_envs, 12, 1000, 0.02
        self.device = torch.device(device)
        self.episode_length_buf = torch.zeros(num_envs, dtype=torch.long, device=self.device)
        self.cfg = {"task": "jump", "robot": "go2"}
        self._gen = torch.Generator(device=self.device).manual_seed(seed)

    def get_observations(self) -> TensorDict:
        n, dev, g = self.num_envs, self.device, self._gen
        return TensorDict({k: torch.randn(n, d, generator=g, device=dev) for k, d in GROUP_DIMS.items()},
                          batch_size=[n], device=dev)

    def step(self, actions: torch.Tensor):
        n, dev, g = self.num_envs, self.device, self._gen
        reward = torch.randn(n, generator=g, device=dev)
        terminated = torch.rand(n, generator=g, device=dev) < 0.005
        truncated = torch.zeros(n, dtype=torch.bool, device=dev)
        return self.get_observations(), reward, terminated, truncated, {"time_outs": truncated, "log": {}}

    def deployment_info(self) -> dict:
        return {}

    def close(self) -> None:
        pass


def make_env(kind: str, cfg: TrainCfg) -> Any:
    if kind == "synthetic":
        return SyntheticEnv(cfg.num_envs, cfg.device, cfg.seed)
    import gymnasium as gym

    import omninet_gym

    return gym.make(omninet_gym.task_id(cfg.task, cfg.robot), num_envs=cfg.num_envs, device=cfg.device, seed=cfg.seed)


def sync(device: str) -> None:
    if device.startswith("cuda"):
        torch.cuda.synchronize()


def run_rollout(runner: Any, device: str) -> dict[str, float]:
    """One rollout exactly as OnPolicyRunner.learn does it, timing env.step separately from the policy."""
    alg, env = runner.alg, runner.env
    obs = env.get_observations().to(device)
    t_sim = t_inf = 0.0
    with torch.inference_mode():
        for _ in range(runner.cfg["num_steps_per_env"]):
            t0 = time.perf_counter()
            actions = alg.act(obs)
            sync(device)
            t1 = time.perf_counter()
            obs, rewards, dones, extras = env.step(actions.to(env.device))
            t2 = time.perf_counter()
            obs, rewards, dones = obs.to(device), rewards.to(device), dones.to(device)
            alg.process_env_step(obs, rewards, dones, extras)
            sync(device)
            t3 = time.perf_counter()
            t_sim += t2 - t1
            t_inf += (t1 - t0) + (t3 - t2)
        t0 = time.perf_counter()
        alg.compute_returns(obs)
        sync(device)
        t_inf += time.perf_counter() - t0
    return {"simulation_s": t_sim, "inference_s": t_inf}


def bench_one(args: argparse.Namespace, precision: str, fused: bool = True, epochs: int = 5, mini_batches: int = 4,
              rollout: str = "fp32") -> dict[str, Any]:
    from omninet_rl.rsl import OmniNetRunner

    cfg = make_train_cfg("paper", num_envs=args.num_envs, device=args.device, task=args.task, robot=args.robot)
    cfg.num_steps_per_env = args.steps
    cfg.algorithm.use_mixed_precision = precision == "bf16"
    cfg.algorithm.num_learning_epochs = epochs
    cfg.algorithm.num_mini_batches = mini_batches
    cfg.algorithm.fused_optimizer = fused
    cfg.algorithm.rollout_mixed_precision = rollout == "bf16"
    torch.manual_seed(0)
    env = make_env(args.env, cfg)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OmniNetRunner(env, cfg, log_dir=None, device=args.device, export_on_save=False)
    runner.alg.train_mode()
    updates, sims, infs = [], [], []
    for _ in range(args.warmup + args.repeats):
        split = run_rollout(runner, args.device)
        sync(args.device)
        t0 = time.perf_counter()
        runner.alg.update()
        sync(args.device)
        updates.append(time.perf_counter() - t0)
        sims.append(split["simulation_s"])
        infs.append(split["inference_s"])
    env.close()
    keep = slice(args.warmup, None)
    res: dict[str, Any] = {
        "precision": precision,
        "fused_optimizer": fused,
        "epochs": epochs,
        "mini_batches": mini_batches,
        "rollout_precision": rollout,
        "update_s": updates[keep],
        "update_min_s": min(updates[keep]),
        "update_median_s": statistics.median(updates[keep]),
        "inference_median_s": statistics.median(infs[keep]),
    }
    if args.env == "real":
        res["simulation_median_s"] = statistics.median(sims[keep])
    return res


def machine_info(args: argparse.Namespace) -> dict[str, Any]:
    cpu = platform.processor()
    with contextlib.suppress(OSError):
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    info = {"cpu": cpu, "cores": os.cpu_count(), "torch_threads": torch.get_num_threads(),
            "torch": str(torch.__version__), "device": args.device,
            "omp_wait_policy": os.environ.get("OMP_WAIT_POLICY")}
    if args.device.startswith("cuda"):
        info["gpu"] = torch.cuda.get_device_name(0)
    return info


def main(argv: list[str] | None = None) -> dict[str, Any]:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--num-envs", type=int, default=4096, help="envs (paper: 4096)")
    p.add_argument("--steps", type=int, default=24, help="steps per env per iteration (paper: 24)")
    p.add_argument("--precision", nargs="+", choices=("fp32", "bf16"), default=["fp32", "bf16"])
    p.add_argument("--repeats", type=int, default=3, help="timed updates per precision")
    p.add_argument("--warmup", type=int, default=1, help="untimed updates first")
    p.add_argument("--epochs", type=int, nargs="+", default=[5], help="PPO epochs per update (paper/authors: 5)")
    p.add_argument("--mini-batches", type=int, nargs="+", default=[4], help="mini-batches per epoch (paper/authors: 4)")
    p.add_argument("--rollout-precision", nargs="+", choices=("fp32", "bf16"), default=["fp32"],
                   help="precision of the rollout's policy inference (AlgorithmCfg.rollout_mixed_precision)")
    p.add_argument("--threads", type=int, default=None, help="torch.set_num_threads (default: torch's)")
    p.add_argument("--device", default="cpu")
    p.add_argument("--env", choices=("synthetic", "real"), default="synthetic",
                   help="synthetic: learner only; real: MuJoCo env too (simulation/inference/update split)")
    p.add_argument("--task", default="jump")
    p.add_argument("--robot", default="go2")
    p.add_argument("--optimizer", nargs="+", choices=("fused", "foreach"), default=["fused"],
                   help="Adam kernel(s) to time: fused (the default since it is faster) and/or foreach (rsl-rl's)")
    p.add_argument("--json", default=None, metavar="PATH", help="write results as JSON ('-' = stdout)")
    args = p.parse_args(argv)
    if args.threads:
        torch.set_num_threads(args.threads)

    load_before = os.getloadavg()
    results = [bench_one(args, prec, opt == "fused", e, m, roll) for prec in args.precision for opt in args.optimizer
               for e in args.epochs for m in args.mini_batches for roll in args.rollout_precision]
    out = {
        "what": "EstimatorPPO.update() (epochs x mini-batches per result), paper networks",
        "num_envs": args.num_envs,
        "steps_per_env": args.steps,
        "samples": args.num_envs * args.steps,
        "env": args.env,
        "machine": machine_info(args),
        "loadavg_before": load_before,
        "loadavg_after": os.getloadavg(),
        "results": results,
    }
    print(f"{args.num_envs} envs x {args.steps} steps = {out['samples']} samples, {args.env} env, "
          f"{out['machine']['torch_threads']} torch threads, load {load_before[0]:.2f} -> {out['loadavg_after'][0]:.2f}")
    for r in results:
        iteration = r["update_median_s"] + r["inference_median_s"] + r.get("simulation_median_s", 0.0)
        line = (f"  {r['precision']} {'fused' if r['fused_optimizer'] else 'foreach'} Adam "
                f"{r['epochs']}x{r['mini_batches']}: update min {r['update_min_s']:.2f} s / median {r['update_median_s']:.2f} s, "
                f"inference ({r['rollout_precision']}) {r['inference_median_s']:.2f} s")
        if "simulation_median_s" in r:
            line += (f", simulation {r['simulation_median_s']:.2f} s; iteration {iteration:.2f} s = "
                     f"{out['samples'] / iteration:.0f} env-steps/s")
        print(line)
    if args.json:
        text = json.dumps(out, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text + "\n")
    return out


if __name__ == "__main__":
    main()
