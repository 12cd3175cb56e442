"""Training-time ramps that make omnidirectional jumps emerge (``CurriculumCfg``): a command curriculum that widens
the planar and yaw-rate commands, and a take-off assist annealed to zero.

Both are functions of the policy steps per env since training began (``env.common_step_counter``, which a resumed
run restores from its checkpoint's iteration), counted from the recipe stage that starts them, so a run can stop and
resume anywhere. Everything else a stage changes is part of the env it builds (``omninet_gym.recipe``).
"""

from __future__ import annotations

import torch

from omninet_gym.config import CurriculumCfg


def _progress(step: int, steps: int) -> float:
    return 1.0 if steps <= 0 else min(1.0, max(0.0, step / steps))


def command_scale(cfg: CurriculumCfg, step: int) -> float:
    """Factor on drawn v_x, v_y and yaw-rate commands at ``step``: from ``command_scale_start`` up to 1."""
    s0 = cfg.command_scale_start
    return s0 + (1.0 - s0) * _progress(step - cfg.command_ramp_origin, cfg.command_ramp_steps)


def assist_fraction(cfg: CurriculumCfg, step: int) -> float:
    """Fraction of jump lift-offs assisted at ``step``: ``takeoff_assist`` falling linearly to 0."""
    if cfg.takeoff_assist <= 0 or cfg.takeoff_assist_steps <= 0:
        return 0.0
    if step < cfg.takeoff_assist_origin:
        return 0.0
    return cfg.takeoff_assist * (1.0 - _progress(step - cfg.takeoff_assist_origin, cfg.takeoff_assist_steps))


def assist_velocity(command: torch.Tensor, base_quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """World-frame planar velocity (n, 2) and yaw rate (n,) that fulfil ``command`` (n, 4) [v_x, v_y, yaw rate,
    h] in the heading frame of ``base_quat`` (n, 4, wxyz)."""
    w, x, y, z = base_quat.unbind(-1)
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s = torch.cos(yaw), torch.sin(yaw)
    vx, vy = command[:, 0], command[:, 1]
    return torch.stack([c * vx - s * vy, s * vx + c * vy], dim=-1), command[:, 2]


__all__ = ["assist_fraction", "assist_velocity", "command_scale"]
