"""Checked inputs of the env's public methods: actions and env ids, refused with a message naming the problem."""

from __future__ import annotations

from typing import Any

import numpy as np
import torch

from omninet_gym.utils.torch_ops import normalize_device


def check_action(action: Any, num_envs: int, num_actions: int, device: torch.device) -> torch.Tensor:
    """``action`` as a float32 tensor on ``device``.

    Args:
        action: A torch tensor or numpy array of shape (num_envs, num_actions), floating point, finite.

    Returns:
        Shape (num_envs, num_actions), float32.

    Raises:
        ValueError: naming what is wrong (type, shape, dtype, device, NaN / Inf and the first envs that have them).
    """
    if isinstance(action, np.ndarray):
        action = torch.as_tensor(action, dtype=torch.float32, device=device)
    if not isinstance(action, torch.Tensor):
        raise ValueError(f"actions must be a torch.Tensor or numpy array of shape ({num_envs}, {num_actions}), got "
                         f"{type(action).__name__}")
    if action.shape != (num_envs, num_actions):
        raise ValueError(f"actions must have shape ({num_envs}, {num_actions}), got {tuple(action.shape)}")
    if not action.dtype.is_floating_point:
        raise ValueError(f"actions must be a floating-point tensor, got {action.dtype}")
    if action.device != device and normalize_device(action.device) != device:
        raise ValueError(f"actions are on {action.device}, the env is on {device}")
    if not torch.isfinite(action).all():
        bad = (~torch.isfinite(action).all(dim=1)).nonzero().squeeze(-1)[:5].tolist()
        raise ValueError(f"actions contain NaN or Inf (envs {bad}...)")
    return action.to(torch.float32)


def as_env_ids(env_ids: Any, num_envs: int, device: torch.device) -> torch.Tensor:
    """``env_ids`` as a long tensor on ``device``.

    Args:
        env_ids: None (all envs), an int, a sequence or tensor of ints in [0, num_envs), or a bool mask of length
            num_envs.

    Returns:
        Shape (n,), long.

    Raises:
        ValueError: for negative, out-of-range or repeated ids, floats, a single bool or a mask of the wrong length.
    """
    if env_ids is None:
        return torch.arange(num_envs, device=device)
    if isinstance(env_ids, bool):
        raise ValueError("env_ids must be ids or a bool mask, not a single bool")
    ids = torch.as_tensor(env_ids, device=device)
    if ids.dtype == torch.bool:
        if ids.shape != (num_envs,):
            raise ValueError(f"a bool env_ids mask must have shape ({num_envs},), got {tuple(ids.shape)}")
        return ids.nonzero().squeeze(-1)
    if ids.dtype.is_floating_point or ids.is_complex():
        raise ValueError(f"env_ids must be integers, got {ids.dtype}")
    ids = ids.long().reshape(-1)
    if ids.numel() and (int(ids.min()) < 0 or int(ids.max()) >= num_envs):
        raise ValueError(f"env_ids must be in [0, {num_envs}), got {ids.tolist()[:8]}")
    if ids.unique().numel() != ids.numel():
        raise ValueError(f"env_ids contain repeated ids: {ids.tolist()[:8]}")
    return ids


__all__ = ["as_env_ids", "check_action"]
