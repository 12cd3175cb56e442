"""Termination conditions (paper III-A: trunk, thigh, calf or hip contact with the ground; plus roll)."""

from __future__ import annotations

import torch

from .config import TerminationsCfg
from .robot_state import RobotState

# columns of RobotState.body_contact_force by body group
BODY_GROUP_COLUMNS: dict[str, slice] = {
    "trunk": slice(0, 1),
    "hip": slice(1, 5),
    "thigh": slice(5, 9),
    "calf": slice(9, 13),
}


def body_contact(s: RobotState, cfg: TerminationsCfg) -> torch.Tensor:
    """(N,) bool: a configured body group touches the ground."""
    hit = torch.zeros(s.base_pos.shape[0], dtype=torch.bool, device=s.base_pos.device)
    for group in cfg.contact_bodies:
        if group not in BODY_GROUP_COLUMNS:
            raise ValueError(f"unknown contact body group {group!r}; valid: {list(BODY_GROUP_COLUMNS)}")
        hit |= (s.body_contact_force[:, BODY_GROUP_COLUMNS[group]] > cfg.contact_force).any(dim=1)
    return hit


def bad_roll(s: RobotState, cfg: TerminationsCfg) -> torch.Tensor:
    """(N,) bool: |roll| beyond the limit."""
    return s.roll.abs() > cfg.max_roll
