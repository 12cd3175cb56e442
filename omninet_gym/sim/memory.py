"""How many envs fit: a memory estimate per backend, checked before anything is allocated.

``OmniJumpEnv`` refuses a ``num_envs`` whose estimate exceeds the memory available (host RAM for the ``cpu``
backend, free device memory for ``warp`` on CUDA), naming the estimate and the largest count that fits, instead of
growing until the machine swaps or kills the process.
"""

from __future__ import annotations

import torch

CPU_BYTES_PER_ENV = 64 * 1024
"""Host bytes per env of the ``cpu`` backend and the env's buffers: measured 27-46 KiB per env after construction
(Go2 jump, 1024-32768 envs, RSS growth of a fresh process), with headroom for the first steps' contacts."""

WARP_BYTES_PER_ENV = 128 * 1024
"""Device bytes per world of the ``warp`` backend: an upper estimate from MuJoCo Warp's per-world arrays (the dense
constraint Jacobian njmax x nv and the constraint vectors, the contact pool share, mass matrix), not measured."""

FIXED_BYTES = 512 * 2**20
"""Bytes independent of the env count (the model, torch, MuJoCo and the interpreter)."""


def available_bytes(backend: str, device: torch.device) -> int | None:
    """Memory the env can still take: ``MemAvailable`` of the host for ``cpu`` (Linux; None elsewhere), free device
    memory for ``warp`` on CUDA (None on Warp's CPU device: host memory, checked like ``cpu``)."""
    if backend == "warp" and device.type == "cuda":
        free, _ = torch.cuda.mem_get_info(device)
        return int(free)
    try:
        with open("/proc/meminfo", encoding="utf-8") as f:
            for line in f:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        return None
    return None


def check_num_envs(num_envs: int, backend: str, device: torch.device) -> None:
    """Raise ValueError if ``num_envs`` envs would not fit in the memory :func:`available_bytes` reports."""
    avail = available_bytes(backend, device)
    if avail is None:
        return
    per_env = WARP_BYTES_PER_ENV if backend == "warp" and device.type == "cuda" else CPU_BYTES_PER_ENV
    need = FIXED_BYTES + num_envs * per_env
    if need > avail:
        fits = max(0, (avail - FIXED_BYTES) // per_env)
        where = "free device memory" if backend == "warp" and device.type == "cuda" else "available host memory"
        raise ValueError(f"num_envs={num_envs} needs about {need / 2**30:.1f} GiB ({per_env // 1024} KiB per env + "
                         f"{FIXED_BYTES // 2**20} MiB) but only {avail / 2**30:.1f} GiB of {where} is left; at most "
                         f"about {fits} envs fit here")


__all__ = ["CPU_BYTES_PER_ENV", "FIXED_BYTES", "WARP_BYTES_PER_ENV", "available_bytes", "check_num_envs"]
