"""Training-time schedules that make omnidirectional jumps emerge (``CurriculumCfg``): a command curriculum that
widens the planar and yaw-rate commands, a take-off assist annealed to zero, later stages' reward weights, a
later command resampling period, later stand starts and later stand-pose starts.

All are functions of the policy steps per env since training began (``env.common_step_counter``, which a
resumed run restores from its checkpoint's iteration), so a run can stop and resume anywhere in the schedule.
"""

from __future__ import annotations

from collections.abc import Callable

import torch

from .config import CurriculumCfg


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


def reward_weights(cfg: CurriculumCfg, step: int) -> dict[str, float]:
    """Reward weights the stages set at ``step`` (later stages override earlier ones; empty before the first)."""
    out: dict[str, float] = {}
    for at, weights in sorted(cfg.reward_stages, key=lambda stage: stage[0]):
        if step >= at:
            out.update(weights)
    return out


def _latest(stages: tuple[tuple[int, float], ...], step: int, default: float, name: str,
            ok: Callable[[float], bool], need: str) -> float:
    """Value of the latest of ``stages`` (step, value) begun at ``step``, else ``default``; a value failing ``ok``
    raises, naming the config field ``name``."""
    out = default
    for at, value in sorted(stages, key=lambda stage: stage[0]):
        if not ok(value):
            raise ValueError(f"{name}: {need}, got {value} at step {at}")
        if step >= at:
            out = value
    return out


def resampling_time(cfg: CurriculumCfg, step: int, default: float) -> float:
    """Command resampling period [s] at ``step``: the latest ``resampling_stages`` entry begun, else ``default``."""
    return _latest(cfg.resampling_stages, step, default, "resampling_stages", lambda v: v > 0,
                   "a command period must be > 0 s")


def stand_start_probability(cfg: CurriculumCfg, step: int, default: float) -> float:
    """Share of episode starts that are stand starts at ``step``: the latest ``stand_start_stages`` entry begun,
    else ``default``."""
    return _latest(cfg.stand_start_stages, step, default, "stand_start_stages", lambda v: 0.0 <= v <= 1.0,
                   "a probability must be in [0, 1]")


def stand_pose_fraction(cfg: CurriculumCfg, step: int, default: float) -> float:
    """Share of resets that start in the stand pose at ``step``: the latest ``stand_pose_stages`` entry begun, else
    ``default``."""
    return _latest(cfg.stand_pose_stages, step, default, "stand_pose_stages", lambda v: 0.0 <= v <= 1.0,
                   "a share must be in [0, 1]")


def scheduled_terms(cfg: CurriculumCfg) -> set[str]:
    """Reward terms some stage sets (kept by the reward manager even while their weight is 0)."""
    return {name for _, weights in cfg.reward_stages for name in weights}


def assist_velocity(command: torch.Tensor, base_quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """World-frame planar velocity (n, 2) and yaw rate (n,) that fulfil ``command`` (n, 4) [v_x, v_y, yaw rate,
    h] in the heading frame of ``base_quat`` (n, 4, wxyz)."""
    w, x, y, z = base_quat.unbind(-1)
    yaw = torch.atan2(2 * (w * z + x * y), 1 - 2 * (y * y + z * z))
    c, s = torch.cos(yaw), torch.sin(yaw)
    vx, vy = command[:, 0], command[:, 1]
    return torch.stack([c * vx - s * vy, s * vx + c * vy], dim=-1), command[:, 2]


__all__ = ["assist_fraction", "assist_velocity", "command_scale", "resampling_time", "reward_weights",
           "scheduled_terms", "stand_pose_fraction", "stand_start_probability"]
