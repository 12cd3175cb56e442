"""Where one PPO update's time goes, phase by phase, with the achieved FLOP/s beside this CPU's matmul peak.

    python bench/speed/profile_update.py                       # cpu preset (1024 x 24) and paper size (4096 x 24), bf16
    python bench/speed/profile_update.py --num-envs 1024 --precision fp32 --json -

Replays ``EstimatorPPO.update`` (same mini-batches, same loss via ``compute_loss``) with a timer around each phase:
mini-batch gathering, the forward pass (estimator + actor + critic, inside ``compute_loss``), backward, gradient
clipping and the optimizer step. The forward is split further by timing each network alone on the same batch.
FLOPs count the linear layers only (2 x in x out per sample forward, twice that backward); the peak is a bare
(6144 x 512) @ (512 x 512) matmul in the same precision and thread count, so "fraction of peak" says how far each
part is from what this CPU's matrix units deliver on these shapes. Run it on a quiet machine.
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import argparse
import contextlib
import io
import json
import platform
import sys
import time
from pathlib import Path
from typing import Any

import torch
from torch import nn

sys.path.insert(0, str(Path(__file__).resolve().parent))
from update_time import make_env, run_rollout

from omninet_rl.config import make_train_cfg


def linear_flops(module: nn.Module) -> int:
    """Forward FLOPs per sample of every nn.Linear in ``module``."""
    return sum(2 * m.in_features * m.out_features for m in module.modules() if isinstance(m, nn.Linear))


def matmul_peak(dtype: torch.dtype, reps: int = 30) -> float:
    a, b = torch.randn(6144, 512), torch.randn(512, 512)
    a, b = a.to(dtype), b.to(dtype)
    for _ in range(3):
        a @ b
    t0 = time.perf_counter()
    for _ in range(reps):
        a @ b
    return 2 * 6144 * 512 * 512 * reps / (time.perf_counter() - t0)


def profile(num_envs: int, steps: int, precision: str, repeats: int) -> dict[str, Any]:
    from omninet_rl.rsl import OmniNetRunner

    cfg = make_train_cfg("cpu", num_envs=num_envs, device="cpu")
    cfg.num_steps_per_env = steps
    cfg.algorithm.use_mixed_precision = precision == "bf16"
    env = make_env("synthetic", cfg)
    with contextlib.redirect_stdout(io.StringIO()):
        runner = OmniNetRunner(env, cfg, log_dir=None, device="cpu", export_on_save=False)
    alg = runner.alg
    amp = torch.autocast("cpu", dtype=torch.bfloat16, enabled=precision == "bf16")
    phases = {k: 0.0 for k in ("gather", "forward+loss", "backward", "clip", "optimizer", "other")}
    nets = {"estimator": 0.0, "actor_mlp": 0.0, "critic": 0.0}
    total = 0.0
    n_batches = 0
    batch_size = 0
    for rep in range(repeats + 1):
        run_rollout(runner, "cpu")
        t_start = time.perf_counter()
        gen = alg.storage.mini_batch_generator(alg.num_mini_batches, alg.num_learning_epochs)
        t = {k: 0.0 for k in phases}
        while True:
            t0 = time.perf_counter()
            try:
                batch = next(gen)
            except StopIteration:
                break
            t1 = time.perf_counter()
            loss, stats = alg.compute_loss(batch)
            t2 = time.perf_counter()
            alg.optimizer.zero_grad()
            loss.backward()
            t3 = time.perf_counter()
            nn.utils.clip_grad_norm_(alg.actor.parameters(), alg.max_grad_norm)
            nn.utils.clip_grad_norm_(alg.critic.parameters(), alg.max_grad_norm)
            t4 = time.perf_counter()
            alg.optimizer.step()
            t5 = time.perf_counter()
            torch.stack(list(stats.values())).tolist()
            t6 = time.perf_counter()
            for k, a, b in (("gather", t0, t1), ("forward+loss", t1, t2), ("backward", t2, t3), ("clip", t3, t4),
                            ("optimizer", t4, t5), ("other", t5, t6)):
                t[k] += b - a
            if rep > 0:
                batch_size = batch.observations.batch_size[0]
                with torch.no_grad(), amp:  # each network alone on this batch
                    obs = batch.observations
                    hist = alg.actor.history(obs)
                    s0 = time.perf_counter()
                    est = alg.actor.estimator(hist)
                    s1 = time.perf_counter()
                    latent = torch.cat([est[:, : alg.actor.num_actor_estimates], alg.actor.obs_normalizer(obs["policy"])],
                                       dim=-1)
                    alg.actor.mlp(latent)
                    s2 = time.perf_counter()
                    alg.critic(obs)
                    s3 = time.perf_counter()
                nets["estimator"] += s1 - s0
                nets["actor_mlp"] += s2 - s1
                nets["critic"] += s3 - s2
                n_batches += 1
        obs_all = alg.storage.observations.flatten(0, 1)
        alg.actor.update_normalization(obs_all)
        alg.critic.update_normalization(obs_all)
        alg.storage.clear()
        if rep > 0:  # the first update warms up allocators and oneDNN kernels
            for k in phases:
                phases[k] += t[k] / repeats
            total += (time.perf_counter() - t_start) / repeats
    per_update = n_batches / repeats
    nets = {k: v / repeats for k, v in nets.items()}
    fl = {"estimator": linear_flops(alg.actor.estimator), "actor_mlp": linear_flops(alg.actor.mlp),
          "critic": linear_flops(alg.critic)}
    fwd_flops = sum(fl.values()) * batch_size * per_update
    peak = matmul_peak(torch.bfloat16 if precision == "bf16" else torch.float32)
    out = {
        "num_envs": num_envs, "steps": steps, "precision": precision, "threads": torch.get_num_threads(),
        "mini_batches_per_update": per_update, "mini_batch_size": batch_size,
        "update_s": total, "phases_s": phases,
        "forward_alone_s": nets,
        "flops_forward_per_update": fwd_flops,
        "achieved_gflops": {
            "forward (inside the loss)": fwd_flops / phases["forward+loss"] / 1e9,
            "backward": 2 * fwd_flops / phases["backward"] / 1e9,
            **{f"{k} forward alone": fl[k] * batch_size * per_update / max(v, 1e-9) / 1e9 for k, v in nets.items()},
        },
        "matmul_peak_gflops": peak / 1e9,
    }
    return out


def main(argv: list[str] | None = None) -> list[dict[str, Any]]:
    p = argparse.ArgumentParser(description=(__doc__ or "").split("\n\n")[0])
    p.add_argument("--num-envs", type=int, nargs="+", default=[1024, 4096])
    p.add_argument("--steps", type=int, default=24)
    p.add_argument("--precision", choices=("bf16", "fp32"), default="bf16")
    p.add_argument("--repeats", type=int, default=2)
    p.add_argument("--json", default=None, metavar="PATH", help="write the results as JSON ('-' = stdout)")
    a = p.parse_args(argv)
    results = []
    for n in a.num_envs:
        r = profile(n, a.steps, a.precision, a.repeats)
        r["cpu"] = platform.processor() or platform.machine()
        r["load_avg"] = os.getloadavg()
        results.append(r)
        ph = r["phases_s"]
        print(f"{n} x {a.steps} {a.precision}: update {r['update_s']:.2f} s = " +
              ", ".join(f"{k} {v:.2f}" for k, v in ph.items()) +
              " | nets alone: " + ", ".join(f"{k} {v:.2f}" for k, v in r["forward_alone_s"].items()) +
              " | GFLOP/s: " + ", ".join(f"{k} {v:.0f}" for k, v in r["achieved_gflops"].items()) +
              f" | matmul peak {r['matmul_peak_gflops']:.0f}", flush=True)
    if a.json == "-":
        print(json.dumps(results, indent=2))
    elif a.json:
        Path(a.json).write_text(json.dumps(results, indent=2) + "\n")
    return results


if __name__ == "__main__":
    main()
