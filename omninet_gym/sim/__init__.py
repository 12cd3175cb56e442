"""Simulation backends behind one interface (``SimBackend``)."""

from __future__ import annotations

import mujoco
import torch

from omninet_gym.sim.base import ModelIndex, SimBackend, SimState
from omninet_gym.sim.cpu import CpuBackend

BACKENDS: tuple[str, ...] = ("cpu", "warp")
"""Backend names accepted by ``make_backend``."""


def make_backend(
    name: str, model: mujoco.MjModel, num_envs: int, device: torch.device | str = "cpu", nthread: int = 0,
    nconmax: int = 24,
) -> SimBackend:
    """Build a backend by name: ``cpu`` (MuJoCo batch, native threads) or ``warp`` (MuJoCo Warp; ``nconmax``:
    contacts per world in its shared pool, ignored by ``cpu``)."""
    if name == "cpu":
        return CpuBackend(model, num_envs, device=device, nthread=nthread)
    if name == "warp":
        try:
            from omninet_gym.sim.warp import WarpBackend
        except ImportError as e:  # mujoco-warp / warp-lang are an optional extra
            raise ImportError(f"backend='warp' needs MuJoCo Warp ({e}): pip install omninet[warp]") from e

        return WarpBackend(model, num_envs, device=device, nthread=nthread, nconmax=nconmax)
    raise ValueError(f"unknown backend {name!r}; valid backends: {list(BACKENDS)}")


__all__ = ["BACKENDS", "ModelIndex", "SimBackend", "SimState", "make_backend"]
