"""Simulation backends behind one interface (``SimBackend``)."""

from __future__ import annotations

import mujoco
import torch

from .base import CONTACT_GROUPS, ModelIndex, SimBackend, SimState

BACKENDS: tuple[str, ...] = ("cpu", "warp")
"""Backend names accepted by ``make_backend``."""


def make_backend(
    name: str, model: mujoco.MjModel, num_envs: int, device: torch.device | str = "cpu", nthread: int = 0
) -> SimBackend:
    """Build a backend by name: ``cpu`` (MuJoCo batch, native threads) or ``warp`` (MuJoCo Warp)."""
    if name == "cpu":
        from .cpu import CpuBackend

        return CpuBackend(model, num_envs, device=device, nthread=nthread)
    if name == "warp":
        raise NotImplementedError(
            "the MuJoCo Warp backend is not part of this release yet; use backend='cpu' (see the GPU section of README)"
        )
    raise ValueError(f"unknown backend {name!r}; valid backends: {list(BACKENDS)}")


__all__ = ["BACKENDS", "CONTACT_GROUPS", "ModelIndex", "SimBackend", "SimState", "make_backend"]
