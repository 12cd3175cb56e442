"""User commands (v_x, v_y, yaw rate, jump height): sampled per env, resampled on a timer, or set directly."""

from __future__ import annotations

import warnings

import torch

from omninet_gym.config import CommandsCfg
from omninet_gym.utils.torch_ops import format_ranges, user_stacklevel

COMMAND_NAMES: tuple[str, ...] = ("lin_vel_x", "lin_vel_y", "yaw_rate", "height")
"""Columns of the command tensor."""


def check_commands_cfg(cfg: CommandsCfg) -> None:
    """Raise ValueError naming the first stand-start field of ``cfg`` out of its range (a recipe checks every
    stage's commands with it before the run starts, a ``CommandManager`` when it is built)."""
    lo, hi = cfg.stand_start_s
    if not 0.0 <= cfg.stand_start_probability <= 1.0 or not 0.0 <= lo <= hi:
        raise ValueError("commands: stand_start_probability must be in [0, 1] and stand_start_s a range "
                         f"0 <= lo <= hi [s], got {cfg.stand_start_probability} and {cfg.stand_start_s}")
    if not 0.0 <= cfg.stand_start_in_place <= 1.0:
        raise ValueError(f"commands: stand_start_in_place must be in [0, 1], got {cfg.stand_start_in_place}")
    sh = cfg.stand_start_height
    if sh is not None and not (len(sh) == 2 and cfg.jump_min_height <= sh[0] <= sh[1]):
        raise ValueError("commands: stand_start_height must be a range jump_min_height <= lo <= hi [m] "
                         f"(jump_min_height {cfg.jump_min_height}), got {sh}")


class CommandManager:
    """Holds the (N, 4) command tensor [v_x, v_y, yaw_rate, height] of all envs."""

    def __init__(
        self, cfg: CommandsCfg, num_envs: int, step_dt: float, device: torch.device, generator: torch.Generator
    ):
        self.cfg = cfg
        self.num_envs = num_envs
        self.device = device
        self.gen = generator
        check_commands_cfg(cfg)
        self.command = torch.zeros(num_envs, 4, device=device)
        self.step_dt = step_dt
        self.resample_steps = max(1, round(cfg.resampling_time_s / step_dt))
        self._warned = False
        self.command[:, 3] = cfg.stand_height
        self.stand_start_probability = cfg.stand_start_probability
        """Share of episode starts that are stand starts (``CommandsCfg.stand_start_probability``; a schedule may
        change it)."""
        self.stand_until = torch.zeros(num_envs, dtype=torch.long, device=device)
        """Episode step at which a stand start's jump command is drawn (0: no stand start pending)."""
        self._stand_starts_drawn = False  # until then resample_due skips the stand-start check (no per-step sync)
        self.scale = 1.0
        """Factor on drawn v_x, v_y and yaw-rate commands (the command curriculum, ``omninet_gym.mdp.curriculum``)."""

    @property
    def is_jump(self) -> torch.Tensor:
        """(N,) bool: the height command asks for a jump (not stand/trot)."""
        return self.command[:, 3] >= self.cfg.jump_min_height

    def _uniform(self, n: int, lo: float, hi: float) -> torch.Tensor:
        return lo + (hi - lo) * torch.rand(n, device=self.device, generator=self.gen)

    def start_episodes(self, env_ids: torch.Tensor, at_rest: torch.Tensor | None = None) -> None:
        """Commands of episodes that begin: drawn, or with ``stand_start_probability`` a stand start (a stand
        command for a ``stand_start_s`` draw, then a jump command). ``at_rest`` (bool, one per id, or None: none):
        the episodes that begin at rest in the stand, the only candidates with ``stand_starts_at_rest_only``."""
        self.resample(env_ids)
        self.stand_until[env_ids] = 0
        p = self.stand_start_probability
        only_at_rest = self.cfg.stand_starts_at_rest_only
        if p <= 0 or env_ids.numel() == 0 or (only_at_rest and at_rest is None):
            return
        drawn = self._uniform(int(env_ids.numel()), 0, 1) < p
        if only_at_rest:
            assert at_rest is not None and at_rest.shape == drawn.shape
            drawn &= at_rest
        ids = env_ids[drawn]
        if ids.numel() == 0:
            return
        self._stand_starts_drawn = True
        lo, hi = self.cfg.stand_start_s
        steps = (self._uniform(int(ids.numel()), lo, hi) / self.step_dt).round().long().clamp_min(1)
        self.command[ids] = torch.tensor([0.0, 0.0, 0.0, self.cfg.stand_height], device=self.device)
        self.stand_until[ids] = steps

    def resample(self, env_ids: torch.Tensor, allow_stand: bool = True,
                 height: tuple[float, float] | None = None) -> None:
        """Draw new commands for ``env_ids`` (``allow_stand=False``: jump commands only; ``height``: the jump-height
        range, instead of ``height`` / ``height_levels``)."""
        n = int(env_ids.numel())
        if n == 0:
            return
        c = self.cfg
        vx = self._uniform(n, *c.lin_vel_x)
        vy = self._uniform(n, *c.lin_vel_y)
        small = torch.hypot(vx, vy) <= c.min_speed
        if c.zero_velocity_probability > 0:
            small |= self._uniform(n, 0, 1) < c.zero_velocity_probability
        vx = torch.where(small, 0.0, vx) * self.scale
        vy = torch.where(small, 0.0, vy) * self.scale
        yaw = self._uniform(n, *c.yaw_rate) * self.scale
        if c.zero_yaw_probability > 0:
            yaw = torch.where(self._uniform(n, 0, 1) < c.zero_yaw_probability, 0.0, yaw)
        if height is not None:
            h = self._uniform(n, *height)
        elif c.height_levels:
            levels = torch.tensor(c.height_levels, device=self.device)
            h = levels[torch.randint(len(levels), (n,), device=self.device, generator=self.gen)]
        else:
            h = self._uniform(n, *c.height)
        stand = self._uniform(n, 0, 1) < c.stand_probability
        h = torch.where(stand & allow_stand, c.stand_height, h)
        self.command[env_ids] = torch.stack([vx, vy, yaw, h], dim=-1)

    def resample_due(self, episode_length: torch.Tensor) -> None:
        """Resample envs whose episode time hit a multiple of the resampling period."""
        due = (episode_length % self.resample_steps == 0) & (episode_length > 0)
        ids = due.nonzero().squeeze(-1)
        if ids.numel():
            self.resample(ids)
        if not self._stand_starts_drawn:
            return
        ends = (self.stand_until > 0) & (episode_length >= self.stand_until)  # a stand start's jump begins
        ids = ends.nonzero().squeeze(-1)
        if ids.numel():
            self.resample(ids, allow_stand=False, height=self.cfg.stand_start_height)
            if self.cfg.stand_start_in_place > 0:
                in_place = ids[self._uniform(int(ids.numel()), 0, 1) < self.cfg.stand_start_in_place]
                self.command[in_place, :3] = 0.0
            self.stand_until[ids] = 0

    def ranges(self) -> torch.Tensor:
        """(4, 2) min/max of each command column over everything ``resample`` can draw."""
        c = self.cfg
        hs = list(c.height_levels) if c.height_levels else list(c.height)
        hs.append(c.stand_height)
        if c.stand_start_height is not None:
            hs.extend(c.stand_start_height)
        return torch.tensor(
            [list(c.lin_vel_x), list(c.lin_vel_y), list(c.yaw_rate), [min(hs), max(hs)]], device=self.device
        )

    def set(self, command: torch.Tensor, env_ids: torch.Tensor | None = None) -> None:
        """Set commands (n, 4) or (4,) for ``env_ids`` (all if None); out-of-range values are clipped
        with one warning (or rejected with ``clip_out_of_range=False``)."""
        command = torch.as_tensor(command, dtype=torch.float32, device=self.device)
        if command.dim() == 0 or command.shape[-1] != 4 or command.dim() > 2:
            raise ValueError(f"commands must have shape (n, 4) or (4,) as {COMMAND_NAMES}, got {tuple(command.shape)}")
        if not torch.isfinite(command).all():
            raise ValueError("commands must be finite")
        ids = torch.arange(self.num_envs, device=self.device) if env_ids is None else env_ids.to(self.device)
        if command.dim() == 2 and command.shape[0] not in (1, int(ids.numel())):
            raise ValueError(f"got {command.shape[0]} command rows for {int(ids.numel())} envs (give one row per env "
                             "id, or one (4,) command for all)")
        command = command.expand(int(ids.numel()), 4)
        r = self.ranges()
        clipped = torch.maximum(torch.minimum(command, r[:, 1]), r[:, 0])
        if not torch.equal(clipped, command):
            bad = [COMMAND_NAMES[i] for i in range(4) if not torch.equal(clipped[:, i], command[:, i])]
            msg = f"commands {bad} outside the trained ranges {format_ranges(COMMAND_NAMES, r.tolist())}"
            if not self.cfg.clip_out_of_range:
                raise ValueError(msg)
            if not self._warned:
                warnings.warn(msg + "; clipped to the ranges", stacklevel=user_stacklevel())
                self._warned = True
        self.command[ids] = clipped
        self.stand_until[ids] = 0  # a set command replaces a pending stand start's jump
