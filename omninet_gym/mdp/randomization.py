"""Domain randomisation (paper Table II) and initial-state noise, each switchable in ``DomainRandCfg``.

Model parameters are drawn once per env at start-up ("randomized at the initialization stage", paper
III-A) and written as per-env model fields of the backend; the actuation delay is drawn per episode.
"""

from __future__ import annotations

from collections.abc import Callable

import torch
from omninet_robots import RobotSpec

from omninet_gym.config import DomainRandCfg
from omninet_gym.sim import SimBackend
from omninet_gym.sim.motors import apply_strength


class DomainRandomizer:
    """Draws and applies the randomisations of one env batch."""

    def __init__(
        self,
        cfg: DomainRandCfg,
        backend: SimBackend,
        robot: RobotSpec,
        num_envs: int,
        sim_dt: float,
        device: torch.device,
        generator: torch.Generator,
    ):
        self.cfg = cfg
        self.backend = backend
        self.robot = robot
        self.num_envs = num_envs
        self.sim_dt = sim_dt
        self.device = device
        self.gen = generator
        self.delay_substeps = torch.zeros(num_envs, dtype=torch.long, device=device)
        """Per-env actuation delay in physics substeps, redrawn at every reset."""
        lo, hi = cfg.stand_pose_scale
        if not 0.0 <= cfg.stand_pose_start_fraction <= 1.0 or not 0.0 < lo <= hi:
            raise ValueError("randomization: stand_pose_start_fraction must be in [0, 1] and stand_pose_scale a range "
                             f"0 < lo <= hi, got {cfg.stand_pose_start_fraction} and {cfg.stand_pose_scale}")
        if cfg.stand_pose_start_fraction > 0 and robot.stand_joint_pos is None:
            raise ValueError(f"stand_pose_start_fraction needs the robot's stand_joint_pos; {robot.name} has none")
        self.stand_pose_fraction = cfg.stand_pose_start_fraction
        """Share of resets that start in the stand pose (the config's, or a training stage's)."""
        self._stand_pose = None if robot.stand_joint_pos is None else torch.tensor(
            robot.stand_joint_pos, dtype=torch.float32, device=device)
        self.motor_strength = torch.ones(num_envs, 12, device=device)
        """Per-env, per-joint motor strength: scales the torque at any tracking error and speed (``motors``)."""
        self.friction = torch.ones(num_envs, device=device)
        self.payload = torch.zeros(num_envs, device=device)
        self.com_shift = torch.zeros(num_envs, 2, device=device)

    def _u(self, shape: tuple[int, ...], lo: float, hi: float) -> torch.Tensor:
        return lo + (hi - lo) * torch.rand(shape, device=self.device, generator=self.gen)

    @property
    def uses_delay(self) -> bool:
        return self.cfg.actuation_delay and self.cfg.actuation_delay_range_s[1] >= 0.5 * self.sim_dt

    def apply_startup(self) -> None:
        """Draw the per-env model parameters and write them into the backend's models."""
        c, b, n = self.cfg, self.backend, self.num_envs
        idx = b.index
        base = idx.base_body_id
        if c.payload:
            self.payload = self._u((n,), *c.payload_range)
            mass = b.model_field("body_mass")
            inertia = b.model_field("body_inertia")
            m0 = float(b.model.body_mass[base])
            new_mass = (m0 + self.payload.cpu().double().numpy()).clip(0.5, None)
            mass[:, base] = new_mass
            inertia[:, base] = b.model.body_inertia[base][None, :] * (new_mass / m0)[:, None]
        if c.com_shift:
            self.com_shift = self._u((n, 2), *c.com_shift_range)
            ipos = b.model_field("body_ipos")
            ipos[:, base, :2] = b.model.body_ipos[base, :2][None, :] + self.com_shift.cpu().double().numpy()
        if c.friction:
            self.friction = self._u((n,), *c.friction_range)
            fr = b.model_field("geom_friction")
            fr[:, idx.robot_geom_ids, 0] = self.friction.cpu().double().numpy()[:, None]
        if c.motor_strength:
            self.motor_strength = self._u((n, 12), *c.motor_strength_range)
            apply_strength(b.model, b.model_field, self.motor_strength.cpu().double().numpy())
        if c.joint_friction:
            loss = b.model_field("dof_frictionloss")
            loss[:, 6:] = self._u((n, 1), *c.joint_friction_range).cpu().double().numpy()
        b.commit_model_fields()

    def resample_episode(self, env_ids: torch.Tensor) -> None:
        """Per-episode draws (actuation delay) for ``env_ids``."""
        if not self.uses_delay or env_ids.numel() == 0:
            return
        lo, hi = self.cfg.actuation_delay_range_s
        delay_s = self._u((int(env_ids.numel()),), lo, hi)
        self.delay_substeps[env_ids] = torch.round(delay_s / self.sim_dt).long()

    def initial_state(
        self, env_ids: torch.Tensor, default_qpos: torch.Tensor, joint_range: torch.Tensor,
        lift: Callable[[torch.Tensor], torch.Tensor], xy_spread: float = 0.0,
    ) -> tuple[torch.Tensor, torch.Tensor, torch.Tensor | None]:
        """Initial (qpos, qvel, stand) of ``env_ids``: the home pose with the configured noise, x, y drawn U(+-r)
        with r the larger of ``init_xy_range`` and ``xy_spread`` (the terrain's), moved up by ``lift(qpos)`` (n,):
        how far the drawn pose (n, 7 + 12; joints and heading drawn) must move for its lowest foot to touch the
        ground (``TerrainHeights.spawn_lift``). ``stand`` (n,) bool marks the stand-pose starts (None while
        ``stand_pose_fraction`` is 0)."""
        c, n = self.cfg, int(env_ids.numel())
        qpos = default_qpos.expand(n, -1).clone()
        spread = max(c.init_xy_range, xy_spread)
        if spread > 0:
            qpos[:, :2] += self._u((n, 2), -spread, spread)
        lo, hi = c.init_joint_scale
        if (lo, hi) != (1.0, 1.0):
            qpos[:, 7:] = qpos[:, 7:] * self._u((n, 12), lo, hi)
            qpos[:, 7:] = torch.maximum(torch.minimum(qpos[:, 7:], joint_range[:, 1]), joint_range[:, 0])
        if c.init_yaw_range > 0:
            half = 0.5 * self._u((n,), -c.init_yaw_range, c.init_yaw_range)
            qpos[:, 3] = torch.cos(half)
            qpos[:, 4:6] = 0.0
            qpos[:, 6] = torch.sin(half)
        stand = None
        if self.stand_pose_fraction > 0:  # a share starts at rest in the straight-legged stand (no host sync)
            assert self._stand_pose is not None, "refused when the env is built"
            stand = self._u((n,), 0.0, 1.0) < self.stand_pose_fraction
            q = self._stand_pose * self._u((n, 12), *c.stand_pose_scale)
            q = torch.maximum(torch.minimum(q, joint_range[:, 1]), joint_range[:, 0])
            qpos[:, 7:] = torch.where(stand[:, None], q, qpos[:, 7:])
        qpos[:, 2] += lift(qpos)
        qvel = torch.zeros(n, 18, device=self.device)
        if c.init_base_velocity > 0:
            qvel[:, :6] = self._u((n, 6), -c.init_base_velocity, c.init_base_velocity)
            if stand is not None:
                qvel = torch.where(stand[:, None], 0.0, qvel)
        if c.landing_start_fraction > 0:  # a share starts as a jump's landing: raised, falling, moving, turning
            land = self._u((n,), 0.0, 1.0) < c.landing_start_fraction
            if stand is not None:
                land &= ~stand
            k = int(land.sum())
            qpos[land, 2] += self._u((k,), *c.landing_raise)
            qvel[land, 0:2] = self._u((k, 2), -c.landing_planar_speed, c.landing_planar_speed)
            qvel[land, 2] = -self._u((k,), *c.landing_fall_speed)
            qvel[land, 5] = self._u((k,), -c.landing_yaw_rate, c.landing_yaw_rate)
        return qpos, qvel, stand

    def push_velocity(self, n: int) -> torch.Tensor:
        """Planar push velocities (n, 2)."""
        v = self.cfg.push_velocity
        return self._u((n, 2), -v, v)
