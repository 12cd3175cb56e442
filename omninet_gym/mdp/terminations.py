"""When an episode ends: termination terms (paper III-A: trunk, thigh, calf or hip contact with the ground; plus
roll) and truncation terms (time-out, leaving the terrain), as small functions, and the manager that evaluates
and logs them (the shape of ``rewards.RewardManager``).

A term is ``(name, func, time_out)``: ``func(env) -> (N,) bool``; ``time_out`` terms end the episode as a
truncation (the value function bootstraps), the others as a termination; a termination on the same step wins.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import torch

from omninet_gym.config import TerminationsCfg
from omninet_gym.mdp.robot_state import RobotState

if TYPE_CHECKING:
    from omninet_gym.env import OmniJumpEnv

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


def time_out(env: OmniJumpEnv) -> torch.Tensor:
    """(N,) bool: the episode reached its length (``TerminationsCfg.episode_length_s``)."""
    return env.episode_length_buf >= env.max_episode_length


def out_of_bounds(env: OmniJumpEnv) -> torch.Tensor:
    """(N,) bool: the base left the terrain."""
    return ~env.terrain.inside(env.state.base_pos[:, :2])


TERMS: tuple[tuple[str, Callable[[OmniJumpEnv], torch.Tensor], bool], ...] = (
    ("body_contact", lambda env: body_contact(env.state, env.cfg.terminations), False),
    ("bad_roll", lambda env: bad_roll(env.state, env.cfg.terminations), False),
    ("time_out", time_out, True),
    ("out_of_bounds", out_of_bounds, True),
)
"""Every term, in evaluation order: (name, func(env), is a time-out)."""


class TerminationManager:
    """Evaluates the terms each step; keeps the last values for the episode log."""

    def __init__(self, cfg: TerminationsCfg):
        for group in cfg.contact_bodies:
            if group not in BODY_GROUP_COLUMNS:
                raise ValueError(f"unknown contact body group {group!r}; valid: {list(BODY_GROUP_COLUMNS)}")
        self.cfg = cfg
        self.last: dict[str, torch.Tensor] = {}
        self.terminated: torch.Tensor | None = None
        """(N,) bool: the last step's terminations (falls and blow-ups, not time-outs); read by the ``fall`` reward."""

    def compute(self, env: OmniJumpEnv, diverged: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
        """(terminated, truncated), each (N,) bool; a blown-up env (``diverged``) terminates."""
        terminated = diverged.clone()
        truncated = torch.zeros_like(diverged)
        for name, func, is_time_out in TERMS:
            value = func(env)
            self.last[name] = value
            if is_time_out:
                truncated |= value
            else:
                terminated |= value
        self.terminated = terminated
        return terminated, truncated & ~terminated

    def episode_log(self, env_ids: torch.Tensor) -> dict[str, float]:
        """``Episode_Termination/<term>``: how many of the ending envs each term ended (a time-out only counts
        where no termination happened on the same step)."""
        ended_by_termination = torch.zeros_like(self.last["time_out"])
        for name, _, is_time_out in TERMS:
            if not is_time_out:
                ended_by_termination |= self.last[name]
        out = {}
        for name, _, is_time_out in TERMS:
            value = self.last[name] & ~ended_by_termination if is_time_out else self.last[name]
            out[f"Episode_Termination/{name}"] = float(value[env_ids].sum())
        return out
