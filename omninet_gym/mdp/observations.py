"""Observation groups: ``policy`` o_t (46), ``history`` (H x 46), ``estimator_target`` (10), ``height_scan`` (187).

Layouts are data (``POLICY_LAYOUT``, ``ESTIMATE_LAYOUT``) so the deployment JSON written at export and the
env can never disagree. Every group is a fresh tensor each step (rsl-rl stores references to them).
"""

from __future__ import annotations

import torch

from omninet_gym.config import ObservationsCfg
from omninet_gym.mdp.robot_state import RobotState
from omninet_gym.sim.terrain import TerrainHeights

POLICY_LAYOUT: tuple[tuple[str, int, str], ...] = (
    ("base_ang_vel", 3, "ang_vel_scale"),
    ("projected_gravity", 3, ""),
    ("lin_vel_cmd", 2, "lin_vel_cmd_scale"),
    ("yaw_rate_cmd", 1, "yaw_rate_cmd_scale"),
    ("height_cmd", 1, "height_cmd_scale"),
    ("joint_pos_rel", 12, ""),
    ("joint_vel", 12, "joint_vel_scale"),
    ("last_action", 12, ""),
)
"""o_t in order: (name, size, name of the scale field in ``ObservationsCfg`` or "" for 1)."""

ESTIMATE_LAYOUT: tuple[tuple[str, int], ...] = (
    ("base_height", 1),
    ("base_xy", 2),
    ("foot_height", 4),
    ("base_lin_vel_b", 3),
)
"""Estimator target / output in order: P_CoM = {z, x, y} (paper eq. 2), H_feet (4), v (3, body frame)."""

POLICY_DIM = sum(n for _, n, _ in POLICY_LAYOUT)
ESTIMATE_DIM = sum(n for _, n in ESTIMATE_LAYOUT)


def layout_slices(layout: tuple[tuple, ...]) -> dict[str, tuple[int, int]]:
    """Name -> (start, stop) column range of a layout."""
    out, i = {}, 0
    for name, size, *_ in layout:
        out[name] = (i, i + size)
        i += size
    return out


def command_obs(command: torch.Tensor, cfg: ObservationsCfg) -> torch.Tensor:
    """The command columns of o_t (N, 4): v_xy^cmd x2, w_yaw^cmd x0.25, h^cmd x2."""
    return torch.cat(
        [command[:, 0:2] * cfg.lin_vel_cmd_scale, command[:, 2:3] * cfg.yaw_rate_cmd_scale,
         command[:, 3:4] * cfg.height_cmd_scale],
        dim=-1,
    )


COMMAND_COLUMNS = slice(layout_slices(POLICY_LAYOUT)["lin_vel_cmd"][0], layout_slices(POLICY_LAYOUT)["height_cmd"][1])
"""Columns of o_t that ``command_obs`` fills."""


def policy_obs(
    s: RobotState,
    command: torch.Tensor,
    last_action: torch.Tensor,
    default_joint_pos: torch.Tensor,
    cfg: ObservationsCfg,
) -> torch.Tensor:
    """o_t (N, 46): (w x0.25, g, v_xy^cmd x2, w_yaw^cmd x0.25, h^cmd x2, q - q^, qdot x0.05, a_{t-1})."""
    obs = torch.cat(
        [
            s.base_ang_vel_b * cfg.ang_vel_scale,
            s.projected_gravity,
            command_obs(command, cfg),
            s.joint_pos - default_joint_pos,
            s.joint_vel * cfg.joint_vel_scale,
            last_action,
        ],
        dim=-1,
    )
    return obs.clamp(-cfg.clip, cfg.clip)


def estimator_target(s: RobotState, ref_xy: torch.Tensor, heading_frame: bool = False) -> torch.Tensor:
    """Ground truth (N, 10): base height, base (x, y) relative to ``ref_xy`` (the spawn point, or the position at the
    start of the history window with ``heading_frame`` rotating it into the current heading), 4 foot heights, body
    velocity."""
    xy = s.base_pos[:, :2] - ref_xy
    if heading_frame:
        c, si = torch.cos(s.yaw), torch.sin(s.yaw)
        xy = torch.stack([c * xy[:, 0] + si * xy[:, 1], -si * xy[:, 0] + c * xy[:, 1]], dim=-1)
    return torch.cat([s.base_height[:, None], xy, s.foot_height, s.base_lin_vel_b], dim=-1)


class History:
    """The last H frames (policy obs, or any (N, dim) signal), oldest first, current last; flattened (N, H * dim)."""

    def __init__(self, num_envs: int, length: int, dim: int, device: torch.device):
        self.length = length
        self.buf = torch.zeros(num_envs, length, dim, device=device)

    def push(self, frame: torch.Tensor) -> torch.Tensor:
        """Append the current frame; returns a new flattened tensor (the old one is never written)."""
        self.buf = torch.cat([self.buf[:, 1:], frame[:, None, :]], dim=1)
        return self.buf.flatten(1)

    def replace_last(self, frame: torch.Tensor) -> torch.Tensor:
        """Overwrite the current (last) frame without moving the window; returns a new flattened tensor."""
        self.buf = torch.cat([self.buf[:, :-1], frame[:, None, :]], dim=1)
        return self.buf.flatten(1)

    def fill(self, env_ids: torch.Tensor, frame: torch.Tensor) -> None:
        """Fill the whole window of ``env_ids`` with ``frame`` (n, dim) at an episode start."""
        buf = self.buf.clone()
        buf[env_ids] = frame[:, None, :].expand(-1, self.length, -1)
        self.buf = buf


class HeightScan:
    """17 x 11 terrain points at 0.1 m around the base, yaw-aligned (paper: 187 points, 1.6 m x 1.0 m)."""

    def __init__(self, cfg: ObservationsCfg, offset: float, device: torch.device):
        nx, ny = cfg.scan_size
        xs = (torch.arange(nx, device=device) - (nx - 1) / 2) * cfg.scan_spacing
        ys = (torch.arange(ny, device=device) - (ny - 1) / 2) * cfg.scan_spacing
        gx, gy = torch.meshgrid(xs, ys, indexing="ij")  # x-major flatten order, as the authors
        self.points_b = torch.stack([gx, gy], dim=-1).reshape(-1, 2)  # (P, 2) in the yaw frame
        self.cfg = cfg
        self.offset = offset

    @property
    def num_points(self) -> int:
        return self.points_b.shape[0]

    def __call__(self, s: RobotState, terrain: TerrainHeights) -> torch.Tensor:
        """(N, 187): clip(z_base - offset - h(p), -clip, clip) * scale, the authors' encoding
        (docs/notes/sources.md §S2)."""
        n = s.base_pos.shape[0]
        if terrain.flat:
            h = torch.zeros(n, self.num_points, device=s.base_pos.device)
        else:
            c, si = torch.cos(s.yaw)[:, None], torch.sin(s.yaw)[:, None]  # the yaw rotation, in the plane
            px, py = self.points_b[:, 0], self.points_b[:, 1]
            xy = torch.stack([c * px - si * py, si * px + c * py], dim=-1) + s.base_pos[:, None, :2]
            h = terrain(xy)
        rel = s.base_pos[:, 2:3] - self.offset - h
        return rel.clamp(-self.cfg.scan_clip, self.cfg.scan_clip) * self.cfg.scan_scale


def estimator_target_of(mode: str, s: RobotState, spawn_xy: torch.Tensor,
                        window_start_xy: torch.Tensor) -> torch.Tensor:
    """:func:`estimator_target` in the frame ``ObservationsCfg.estimator_xy`` names: ``spawn`` (x, y from the spawn
    point) or ``window`` (from the position at the start of the history window, heading frame). Shape (N, 10)."""
    if mode == "spawn":
        return estimator_target(s, spawn_xy)
    if mode == "window":
        return estimator_target(s, window_start_xy, heading_frame=True)
    raise ValueError(f"unknown observations.estimator_xy {mode!r}; valid: 'spawn', 'window'")
