"""Env-step throughput vs raw physics on the same model and settings.

    python bench/speed/sim_throughput.py --num-envs 4096 [--steps 50] [--task jump] [--robot go2] [--json]
    python bench/speed/sim_throughput.py --num-envs 4096 --backend warp --device cuda     # MuJoCo Warp on a GPU
    python bench/speed/sim_throughput.py --num-envs 1024 --terrain flat rough             # what the height field costs

"full" times ``env.step`` (actions -> targets, physics, state read, jump bookkeeping, rewards, terminations,
resets, observations). "raw" times the backend alone (targets -> physics, no reads) on the env's own
backend, driven by the same kind of actions from the same states, interleaved with the full steps so both
see the same motion regime. Wall and process-CPU times are reported; the ratio uses wall time of quiet
runs (CPU time is the contention-robust cross-check).
"""

from __future__ import annotations

import argparse
import json
import os
import time

import torch

import omninet_gym  # noqa: F401  (registers the ids)
from omninet_gym.env import single_threaded
from omninet_gym.factory import make_env
from omninet_gym.tasks.presets import make_cfg


def _other_load() -> float:
    """1-minute load average minus this process (a crude contention indicator)."""
    return os.getloadavg()[0]


def _sync(device: torch.device) -> None:
    """Wait for queued GPU work, so wall times cover it."""
    if device.type == "cuda":
        torch.cuda.synchronize(device)


def run(num_envs: int, steps: int, task: str, robot: str, action_std: float, warmup: int, seed: int, cone: str,
        backend: str = "cpu", device: str = "cpu", motor: str | None = None, terrain: str = "flat") -> dict:
    cfg = make_cfg(task, robot)
    cfg.sim.cone = cone
    cfg.motor = motor
    cfg.terrain.type = terrain
    env = make_env(task, robot, num_envs=num_envs, seed=seed, cfg=cfg, backend=backend, device=device)
    dev = env.device
    gen = torch.Generator(device=dev).manual_seed(seed)
    c = env.cfg
    for _ in range(warmup):  # leave the spawn drop behind: robots standing, hopping, falling, resetting
        env.step(action_std * torch.randn(num_envs, 12, generator=gen, device=dev))
    _sync(dev)
    full_wall = full_cpu = raw_wall = raw_cpu = 0.0
    delay = env.randomizer.delay_substeps if env.randomizer.uses_delay else None
    load0 = _other_load()
    for _ in range(steps):
        a = action_std * torch.randn(num_envs, 12, generator=gen, device=dev)
        # raw physics from the current states (the env steps again from the result: same regime)
        targets = env.default_joint_pos + c.actions.scale * a
        targets = torch.maximum(torch.minimum(targets, env.joint_range[:, 1]), env.joint_range[:, 0])
        w0, c0 = time.perf_counter(), time.process_time()
        env.backend.step(targets, c.sim.decimation, delay)
        _sync(dev)
        raw_wall += time.perf_counter() - w0
        raw_cpu += time.process_time() - c0
        w0, c0 = time.perf_counter(), time.process_time()
        env.step(a)
        _sync(dev)
        full_wall += time.perf_counter() - w0
        full_cpu += time.process_time() - c0
    # reward computation alone on the final states (issue: < 10 % of env.step)
    reps = 20
    sums = {k: v.clone() for k, v in env.reward_manager.episode_sums.items()}
    compute = single_threaded(env.reward_manager.compute)  # as inside env.step
    w0 = time.perf_counter()
    for _ in range(reps):
        compute(env)
    _sync(dev)
    reward_ms = 1e3 * (time.perf_counter() - w0) / reps
    env.reward_manager.episode_sums = sums
    env.close()
    return {
        "num_envs": num_envs,
        "steps": steps,
        "task": task,
        "robot": robot,
        "cone": c.sim.cone,
        "motor": env.motor,
        "terrain": c.terrain.type,
        "backend": c.backend,
        "device": str(dev),
        "decimation": c.sim.decimation,
        "dt": c.sim.dt,
        "threads": env.backend.nthread if hasattr(env.backend, "nthread") else None,
        "full_env_steps_per_s": num_envs * steps / full_wall,
        "raw_env_steps_per_s": num_envs * steps / raw_wall,
        "ratio_wall": raw_wall / full_wall,
        "ratio_cpu": raw_cpu / full_cpu,
        "full_ms_per_step": 1e3 * full_wall / steps,
        "raw_ms_per_step": 1e3 * raw_wall / steps,
        "full_cpu_ms_per_step": 1e3 * full_cpu / steps,
        "raw_cpu_ms_per_step": 1e3 * raw_cpu / steps,
        "reward_ms_per_step": reward_ms,
        "reward_fraction_of_step": reward_ms / (1e3 * full_wall / steps),
        "load_avg_start": load0,
        "load_avg_end": _other_load(),
    }


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--num-envs", type=int, default=1024)
    p.add_argument("--steps", type=int, default=50, help="timed policy steps")
    p.add_argument("--warmup", type=int, default=50, help="untimed policy steps first")
    p.add_argument("--task", default="jump")
    p.add_argument("--robot", default="go2")
    p.add_argument("--action-std", type=float, default=0.5, help="std of the random actions")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--cone", default="pyramidal", choices=["pyramidal", "elliptic"], help="friction cone")
    p.add_argument("--backend", default="cpu", choices=["cpu", "warp"], help="simulation backend")
    p.add_argument("--device", default="cpu", help="torch device of the env: cpu | cuda | cuda:<i>")
    p.add_argument("--motor", nargs="+", default=["unitree"], choices=["unitree", "dcmotor", "ideal"],
                   help="motor model(s), measured one after the other in the same run")
    p.add_argument("--terrain", nargs="+", default=["flat"], choices=["flat", "rough"],
                   help="ground(s), measured one after the other in the same run (rough: the height field)")
    p.add_argument("--json", action="store_true", help="print one JSON object per motor model and terrain")
    a = p.parse_args()
    for terrain in a.terrain:
        for motor in a.motor:
            r = run(a.num_envs, a.steps, a.task, a.robot, a.action_std, a.warmup, a.seed, a.cone, a.backend,
                    a.device, motor, terrain)
            if a.json:
                print(json.dumps(r))
            else:
                report(r)


def report(r: dict) -> None:
    print(
        f"N={r['num_envs']} {r['task']}/{r['robot']} motor={r['motor']} terrain={r['terrain']} cone={r['cone']} "
        f"threads={r['threads']} "
        f"backend={r['backend']} device={r['device']}\n"
        f"  full env.step : {r['full_env_steps_per_s']:9.0f} env-steps/s  ({r['full_ms_per_step']:.1f} ms/step, "
        f"cpu {r['full_cpu_ms_per_step']:.1f} ms)\n"
        f"  raw physics   : {r['raw_env_steps_per_s']:9.0f} env-steps/s  ({r['raw_ms_per_step']:.1f} ms/step, "
        f"cpu {r['raw_cpu_ms_per_step']:.1f} ms)\n"
        f"  rewards       : {r['reward_ms_per_step']:.2f} ms/step = {100 * r['reward_fraction_of_step']:.1f} % of env.step\n"
        f"  ratio full/raw: {r['ratio_wall']:.3f} (wall), {r['ratio_cpu']:.3f} (cpu)   "
        f"load avg {r['load_avg_start']:.2f} -> {r['load_avg_end']:.2f}"
    )


if __name__ == "__main__":
    main()
