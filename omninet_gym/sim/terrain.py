"""Ground geometry: the flat plane or a rough height field, and terrain-height lookups in torch.

Every env has its own simulated world, so all envs share one terrain; on flat ground they spawn at the origin,
on rough ground spread over ``TerrainCfg.spawn_spread`` (so they meet different bumps). The rough
height field is generated here at load time (smooth random bumps, optionally with a flat patch around the
origin) and written into the model, so no terrain asset ships or downloads. ``TerrainHeights`` answers
"how high is the ground at (x, y)" for the height scan, foot heights and base height above ground.
"""

from __future__ import annotations

import mujoco
import numpy as np
import torch

from omninet_gym.config import TerrainCfg
from omninet_gym.utils.rotations import quat_rotate


def generate_heights(cfg: TerrainCfg, nrow: int, ncol: int, size_x: float, size_y: float) -> np.ndarray:
    """Rough-terrain heights [m], (nrow, ncol) over y (rows) by x (columns), min 0, flat near the origin."""
    rng = np.random.default_rng(cfg.seed)
    xs = np.linspace(-size_x, size_x, ncol)
    ys = np.linspace(-size_y, size_y, nrow)
    cell = 2.0 * size_x / (ncol - 1)
    noise = rng.standard_normal((nrow, ncol))
    # separable Gaussian smoothing sets the bump length scale
    sigma = max(cfg.bump_scale / cell, 1e-6)
    half = int(3 * sigma) + 1
    k = np.exp(-0.5 * (np.arange(-half, half + 1) / sigma) ** 2)
    k /= k.sum()
    smooth = np.apply_along_axis(lambda r: np.convolve(r, k, mode="same"), 1, noise)
    smooth = np.apply_along_axis(lambda c: np.convolve(c, k, mode="same"), 0, smooth)
    smooth -= smooth.min()
    peak = smooth.max()
    heights = smooth / peak * cfg.roughness if peak > 0 else smooth
    # level patch (at the mean height) around the origin, blended over flat_blend
    r = np.hypot(xs[None, :], ys[:, None])
    blend = np.clip((r - cfg.flat_radius) / max(cfg.flat_blend, 1e-6), 0.0, 1.0)
    level = float(heights.mean())
    return level + blend * (heights - level)


class TerrainHeights:
    """Ground height at world (x, y), bilinear on the height field (flat: a constant 0)."""

    def __init__(self, heights: np.ndarray | None, size_x: float, size_y: float, device: torch.device):
        self.device = device
        self.flat = heights is None
        self.size_x, self.size_y = size_x, size_y
        if heights is not None:
            self.grid = torch.as_tensor(heights, dtype=torch.float32, device=device)
            self.nrow, self.ncol = heights.shape

    def __call__(self, xy: torch.Tensor) -> torch.Tensor:
        """Heights (...) at points ``xy`` (..., 2); points off the field read its edge."""
        if self.flat:
            return torch.zeros(xy.shape[:-1], device=xy.device, dtype=xy.dtype)
        u = (xy[..., 0] + self.size_x) / (2 * self.size_x) * (self.ncol - 1)
        v = (xy[..., 1] + self.size_y) / (2 * self.size_y) * (self.nrow - 1)
        u = u.clamp(0, self.ncol - 1.0001)
        v = v.clamp(0, self.nrow - 1.0001)
        c0, r0 = u.floor().long(), v.floor().long()
        fu, fv = u - c0, v - r0
        g = self.grid
        h00 = g[r0, c0]
        h01 = g[r0, c0 + 1]
        h10 = g[r0 + 1, c0]
        h11 = g[r0 + 1, c0 + 1]
        return (h00 * (1 - fu) + h01 * fu) * (1 - fv) + (h10 * (1 - fu) + h11 * fu) * fv

    def spawn_lift(self, qpos: torch.Tensor, feet_b: torch.Tensor, foot_radius: float,
                   margin: float = 0.002) -> torch.Tensor:
        """How far (n,) to move spawns ``qpos`` (n, 7 + 12) up or down from their base height so that the lowest
        foot sphere of each starts ``margin`` above the ground under it and no other foot is inside the ground.
        ``feet_b`` (n, 4, 3): the base-frame foot centres of the spawned pose, which the initial joint noise moves
        up to 10 cm from the home pose's. Reason: at a fixed spawn height extended legs start inside the ground (the
        contact solver throws them out and tips the robot over) and tucked ones drop from up to 15 cm
        (docs/notes/design.md, "Terrain")."""
        feet = qpos[:, None, :3] + quat_rotate(qpos[:, None, 3:7].expand(-1, 4, -1), feet_b)  # world (n, 4, 3)
        need = self(feet[..., :2]) + foot_radius + margin - feet[..., 2]  # (n, 4): each foot down
        return need.max(dim=1).values

    def inside(self, xy: torch.Tensor, margin: float = 1.0) -> torch.Tensor:
        """Whether points lie inside the terrain (always true on flat ground)."""
        if self.flat:
            return torch.ones(xy.shape[:-1], dtype=torch.bool, device=xy.device)
        return (xy[..., 0].abs() < self.size_x - margin) & (xy[..., 1].abs() < self.size_y - margin)


def prepare_terrain(model: mujoco.MjModel, cfg: TerrainCfg, device: torch.device) -> TerrainHeights:
    """Fill the model's height field (rough scenes) and return the matching height lookup.

    The field's elevation is set to the generated terrain's highest point, so the surface MuJoCo collides with is
    exactly ``heights`` and a geom above the terrain's highest point needs no height-field test; with the scene's
    0.2 m top every geom lower than 0.2 m went through one (a rough-ground step costs ≈ 13 % less CPU time;
    benchmark in docs/notes/benchmarks.md, "Rough ground")."""
    if cfg.type == "flat":
        return TerrainHeights(None, 0.0, 0.0, device)
    if cfg.type != "rough":
        raise ValueError(f"unknown terrain type {cfg.type!r}; valid: 'flat', 'rough'")
    if model.nhfield != 1:
        raise ValueError("a rough terrain needs a scene with one height field (scene_rough.xml)")
    nrow, ncol = int(model.hfield_nrow[0]), int(model.hfield_ncol[0])
    size_x, size_y, elevation, _ = (float(v) for v in model.hfield_size[0])
    heights = generate_heights(cfg, nrow, ncol, size_x, size_y)
    if heights.max() > elevation:
        raise ValueError(f"terrain roughness {cfg.roughness} m exceeds the height field's elevation {elevation} m")
    top = max(float(heights.max()), 1e-3)
    model.hfield_size[0, 2] = top
    model.hfield_data[:] = (heights / top).reshape(-1)
    return TerrainHeights(heights, size_x, size_y, device)
