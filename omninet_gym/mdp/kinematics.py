"""Leg kinematics of the quadrupeds: batched closed-form FK, Jacobian and IK (paper eq. 6).

Each leg is hip (axis x) -> lateral offset -> thigh (axis y) -> L1 -> calf (axis y) -> L2 -> foot site. The
geometry is read from the robot's MJCF through a pytorch-kinematics chain, so the closed-form code carries no
robot numbers; the chain also gives an independent FK for cross-checking. The paper's joint-angle pose targets
are IK solutions of constant body-frame foot positions, so they are solved once at start-up
(:func:`ik_pose_targets`, :func:`phase_pose_targets`). Derivation and choices: ``docs/notes/design.md``.
"""

from __future__ import annotations

import contextlib
import dataclasses
import functools
import math
import threading
from collections.abc import Iterator
from os import PathLike
from typing import NamedTuple

import mujoco
import numpy as np
import pytorch_kinematics as pk
import pytorch_kinematics.mjcf as pk_mjcf
import torch
from omninet_robots import FOOT_NAMES, GO2, JOINT_NAMES, LEGS, RobotSpec, get_robot

Vec3 = tuple[float, float, float]
"""A body-frame point (x, y, z) [m]."""

FeetXYZ = tuple[Vec3, Vec3]
"""Left-front and left-rear foot positions; the right legs mirror y."""

DEFAULT_MAX_REACH = 0.95
"""Largest allowed hip-joint-to-foot distance as a fraction of L1 + L2 (the authors' singularity guard)."""


# --------------------------------------------------------------------------------------------------------------
# pytorch-kinematics chain from the MJCF (mujoco 4 work-arounds)
# --------------------------------------------------------------------------------------------------------------


def fixed_base_mjcf(robot_path: str | PathLike[str]) -> str:
    """MJCF text of the robot with the base fixed at the origin, for pytorch-kinematics.

    Removes the free joint (pk only knows hinge/slide joints), the keyframes (their qpos would no longer fit)
    and the sensors (they name the scene's ``floor`` geom, so the robot file alone does not compile), and puts
    the base at the origin so FK is in the base frame.
    """
    spec = mujoco.MjSpec.from_file(str(robot_path))
    free = int(mujoco.mjtJoint.mjJNT_FREE)
    for body in spec.bodies:
        for joint in list(body.joints):
            if int(joint.type) == free:
                spec.delete(joint)
                body.pos = [0.0, 0.0, 0.0]
                body.quat = [1.0, 0.0, 0.0, 0.0]
    for key in list(spec.keys):
        spec.delete(key)
    for sensor in list(spec.sensors):
        spec.delete(sensor)
    return spec.to_xml()


_PK_PATCH_LOCK = threading.Lock()


@contextlib.contextmanager
def _pk_int_joint_types() -> Iterator[None]:
    """Scoped fix for pk's ``JOINT_TYPE_MAP`` on mujoco >= 3.12 (pybind11 3): ``np.int32(3) == mjJNT_HINGE`` is
    False there, so the enum-keyed lookup misses. Re-keys the map with plain ints while the block runs and
    restores pk's own map afterwards (a lock keeps concurrent builds from interleaving)."""
    with _PK_PATCH_LOCK:
        original = pk_mjcf.JOINT_TYPE_MAP
        pk_mjcf.JOINT_TYPE_MAP = {int(k): v for k, v in original.items()}
        try:
            yield
        finally:
            pk_mjcf.JOINT_TYPE_MAP = original


def build_chain(
    robot_path: str | PathLike[str], dtype: torch.dtype = torch.float64, device: str | torch.device = "cpu"
) -> pk.Chain:
    """pytorch-kinematics chain (root ``world`` -> ``base`` at the origin) of a robot MJCF, on ``dtype``/``device``.

    pk stores the MJCF offsets in float32, so even a float64 chain is exact only to ~1e-8 m.
    """
    xml = fixed_base_mjcf(robot_path)
    with _pk_int_joint_types():
        chain = pk.build_chain_from_mjcf(xml)
    # move before any FK: pk caches frame-index tensors on the device of their first use
    return chain.to(dtype=dtype, device=device)


# --------------------------------------------------------------------------------------------------------------
# closed-form leg kinematics
# --------------------------------------------------------------------------------------------------------------


class _Params(NamedTuple):
    """Leg geometry as tensors of one dtype/device, each shaped (4,) or (4, 3)."""

    hip: torch.Tensor
    lateral: torch.Tensor
    l1: torch.Tensor
    l2: torch.Tensor
    thigh_low: torch.Tensor
    max_reach: torch.Tensor


def _wrap_pi(a: torch.Tensor) -> torch.Tensor:
    """Angle wrapped into [-pi, pi)."""
    return torch.remainder(a + math.pi, 2.0 * math.pi) - math.pi


class LegKinematics:
    """Batched closed-form kinematics of the four legs, in the base frame, for any dtype/device.

    Angles are (..., 12) in policy order FL, FR, RL, RR x (hip, thigh, calf); feet are (..., 4, 3).
    """

    def __init__(
        self,
        hip_pos: torch.Tensor,
        lateral: torch.Tensor,
        thigh_length: torch.Tensor,
        calf_length: torch.Tensor,
        thigh_low: torch.Tensor,
        max_reach: float = DEFAULT_MAX_REACH,
        robot_path: str | PathLike[str] | None = None,
    ) -> None:
        self.hip_pos = hip_pos.detach().to(torch.float64).reshape(4, 3).clone()
        """Hip joint positions (4, 3) [m] in the base frame."""
        self.lateral = lateral.detach().to(torch.float64).reshape(4).clone()
        """Signed hip->thigh offset along y (4,) [m]: + for left legs, - for right legs."""
        self.thigh_length = thigh_length.detach().to(torch.float64).reshape(4).clone()
        """Thigh joint -> calf joint distance L1 (4,) [m]."""
        self.calf_length = calf_length.detach().to(torch.float64).reshape(4).clone()
        """Calf joint -> foot site distance L2 (4,) [m]."""
        self.thigh_low = thigh_low.detach().to(torch.float64).reshape(4).clone()
        """Thigh lower limits (4,) [rad]; IK wraps the thigh into [low, low + 2 pi)."""
        if not 0.0 < max_reach < 1.0:
            raise ValueError(f"max_reach must be in (0, 1), got {max_reach}")
        self.max_reach = float(max_reach)
        """IK clamps the hip-joint-to-foot distance to this fraction of L1 + L2."""
        self.robot_path = robot_path
        """MJCF the geometry came from (used by :meth:`fk_chain`)."""
        self._params_cache: dict[tuple[torch.dtype, torch.device], _Params] = {}
        self._chain_cache: dict[tuple[torch.dtype, torch.device], tuple[pk.Chain, torch.Tensor, torch.Tensor]] = {}

    # -- construction ------------------------------------------------------------------------------------------

    @classmethod
    def from_spec(cls, spec: RobotSpec, max_reach: float = DEFAULT_MAX_REACH) -> LegKinematics:
        """Leg geometry of ``spec``'s MJCF, read through a pytorch-kinematics chain."""
        return cls.from_chain(build_chain(spec.robot_path), max_reach=max_reach, robot_path=spec.robot_path)

    @classmethod
    def from_chain(
        cls, chain: pk.Chain, max_reach: float = DEFAULT_MAX_REACH, robot_path: str | PathLike[str] | None = None
    ) -> LegKinematics:
        """Read the leg geometry from a fixed-base chain (FK at q = 0) and check the layout the closed form needs."""
        names = list(chain.get_joint_parameter_names())
        if sorted(names) != sorted(JOINT_NAMES):
            raise ValueError(f"chain joints {names} are not the 12 leg joints {list(JOINT_NAMES)}")
        zero = torch.zeros(1, len(names), dtype=chain.dtype, device=chain.device)
        frames = chain.forward_kinematics_tensor(zero)[:, 0].detach().cpu().to(torch.float64)
        idx = chain.frame_to_idx  # a foot body and its site share the name; the site (deeper, later) wins

        def pos(name: str) -> np.ndarray:
            return frames[idx[name], :3, 3].numpy()

        tol = 1e-6
        hip, lateral, l1, l2, low = [], [], [], [], []
        limits_lo = dict(zip(names, chain.low.detach().cpu().tolist()))
        joints = {j.name: j for j in chain.get_joints()}
        for leg, foot in zip(LEGS, FOOT_NAMES):
            p_hip, p_thigh, p_calf = (pos(f"{leg}_{b}") for b in ("hip", "thigh", "calf"))
            p_foot = pos(foot)
            off_t, off_c, off_f = p_thigh - p_hip, p_calf - p_thigh, p_foot - p_calf
            axes = [joints[f"{leg}_{b}_joint"].axis.detach().cpu().double().numpy() for b in ("hip", "thigh", "calf")]
            rot_ok = all(
                np.allclose(frames[idx[f"{leg}_{b}"], :3, :3].numpy(), np.eye(3), atol=tol)
                for b in ("hip", "thigh", "calf")
            )
            layout_ok = (
                rot_ok
                and np.allclose(axes, [[1, 0, 0], [0, 1, 0], [0, 1, 0]], atol=tol)
                and np.allclose(off_t[[0, 2]], 0.0, atol=tol)
                and np.allclose(off_c[:2], 0.0, atol=tol)
                and np.allclose(off_f[:2], 0.0, atol=tol)
                and off_c[2] < 0.0
                and off_f[2] < 0.0
                and np.sign(off_t[1]) == (1.0 if leg[1] == "L" else -1.0)
            )
            if not layout_ok:
                raise ValueError(f"{leg}: leg layout is not hip(x) -> y offset -> thigh(y) -> -z -> calf(y) -> -z foot")
            hip.append(p_hip)
            lateral.append(off_t[1])
            l1.append(-off_c[2])
            l2.append(-off_f[2])
            low.append(limits_lo[f"{leg}_thigh_joint"])
        t = functools.partial(torch.tensor, dtype=torch.float64)
        return cls(t(np.array(hip)), t(lateral), t(l1), t(l2), t(low), max_reach=max_reach, robot_path=robot_path)

    def _params(self, dtype: torch.dtype, device: torch.device) -> _Params:
        key = (dtype, device)
        if key not in self._params_cache:
            reach = self.max_reach * (self.thigh_length + self.calf_length)
            self._params_cache[key] = _Params(
                *(
                    x.to(dtype=dtype, device=device)
                    for x in (self.hip_pos, self.lateral, self.thigh_length, self.calf_length, self.thigh_low, reach)
                )
            )
        return self._params_cache[key]

    # -- forward -----------------------------------------------------------------------------------------------

    def _sagittal(self, q: torch.Tensor, g: _Params) -> tuple[torch.Tensor, ...]:
        """Per-leg angles and the thigh-frame foot vector (vx, vz) = Ry(q2)[(0,0,-L1) + Ry(q3)(0,0,-L2)]."""
        ql = q.reshape(*q.shape[:-1], 4, 3)
        q1, q2, q3 = ql.unbind(-1)
        s2, c2 = torch.sin(q2), torch.cos(q2)
        s23, c23 = torch.sin(q2 + q3), torch.cos(q2 + q3)
        vx = -g.l1 * s2 - g.l2 * s23
        vz = -g.l1 * c2 - g.l2 * c23
        return q1, s23, c23, vx, vz

    def fk(self, q: torch.Tensor) -> torch.Tensor:
        """Foot site positions (..., 4, 3) in the base frame from joint angles (..., 12)."""
        g = self._params(q.dtype, q.device)
        q1, _, _, vx, vz = self._sagittal(q, g)
        s1, c1 = torch.sin(q1), torch.cos(q1)
        # p = hip + Rx(q1) (vx, lateral, vz)
        y = c1 * g.lateral - s1 * vz
        z = s1 * g.lateral + c1 * vz
        return g.hip + torch.stack((vx, y, z), dim=-1)

    def fk_chain(self, q: torch.Tensor) -> torch.Tensor:
        """Foot site positions (..., 4, 3) through the pytorch-kinematics chain (slow; for cross-checks)."""
        if self.robot_path is None:
            raise ValueError("fk_chain needs the robot MJCF; build with LegKinematics.from_spec")
        key = (q.dtype, q.device)
        if key not in self._chain_cache:
            chain = build_chain(self.robot_path, dtype=q.dtype, device=q.device)
            order = [list(chain.get_joint_parameter_names()).index(n) for n in JOINT_NAMES]
            feet = torch.tensor([chain.frame_to_idx[f] for f in FOOT_NAMES], dtype=torch.long, device=q.device)
            self._chain_cache[key] = (chain, torch.tensor(order, dtype=torch.long, device=q.device), feet)
        chain, order, feet = self._chain_cache[key]
        qb = q.reshape(-1, 12)
        th = torch.empty_like(qb)
        th[:, order] = qb
        mats = chain.forward_kinematics_tensor(th)  # (frames, B, 4, 4)
        return mats[feet, :, :3, 3].transpose(0, 1).reshape(*q.shape[:-1], 4, 3)

    def jacobian(self, q: torch.Tensor) -> torch.Tensor:
        """Per-leg foot Jacobians d p_foot / d (hip, thigh, calf), (..., 4, 3, 3) with columns per joint."""
        g = self._params(q.dtype, q.device)
        q1, s23, c23, vx, vz = self._sagittal(q, g)
        s1, c1 = torch.sin(q1), torch.cos(q1)
        y = c1 * g.lateral - s1 * vz  # foot relative to the hip joint
        z = s1 * g.lateral + c1 * vz
        zero = torch.zeros_like(vx)
        col_hip = torch.stack((zero, -z, y), dim=-1)  # e_x x (p - hip)
        col_thigh = torch.stack((vz, s1 * vx, -c1 * vx), dim=-1)  # Rx(q1) d(vx, ., vz)/dq2
        l2 = g.l2.expand_as(vx)
        col_calf = torch.stack((-l2 * c23, -s1 * l2 * s23, c1 * l2 * s23), dim=-1)
        return torch.stack((col_hip, col_thigh, col_calf), dim=-1)

    # -- inverse -----------------------------------------------------------------------------------------------

    def ik(self, feet: torch.Tensor, hip: torch.Tensor | None = None) -> torch.Tensor:
        """Joint angles (..., 12) that put the foot sites at ``feet`` (..., 4, 3), base frame (paper eq. 6).

        Branch: knee bent backwards (calf <= 0) and the foot below the hip (thigh-frame z < 0). The
        hip-to-foot distance is clamped to ``max_reach * (L1 + L2)``. With ``hip`` (..., 4) given, the hip
        angles are fixed to it and thigh/calf reach the target's projection onto that leg plane, the
        closest point the leg can reach with that hip angle.
        """
        dtype, device = feet.dtype, feet.device
        g = self._params(dtype, device)
        d = feet - g.hip
        n = torch.linalg.vector_norm(d, dim=-1, keepdim=True)
        d = d * torch.clamp(g.max_reach.unsqueeze(-1) / n.clamp_min(torch.finfo(dtype).tiny), max=1.0)
        dx, dy, dz = d.unbind(-1)
        if hip is None:
            # (dy, dz) is (lateral, vz) rotated by q1; the foot-below-hip branch has vz < 0
            vz = -torch.sqrt(torch.clamp(dy * dy + dz * dz - g.lateral * g.lateral, min=torch.finfo(dtype).eps ** 2))
            q1 = _wrap_pi(torch.atan2(dz, dy) - torch.atan2(vz, g.lateral))
        else:
            q1 = hip.to(dtype=dtype, device=device).expand_as(dx)
            vz = -torch.sin(q1) * dy + torch.cos(q1) * dz  # z of Rx(-q1) d; its y (off the leg plane) is dropped
        eps = torch.finfo(dtype).eps
        cos3 = (dx * dx + vz * vz - g.l1 * g.l1 - g.l2 * g.l2) / (2.0 * g.l1 * g.l2)
        q3 = -torch.acos(torch.clamp(cos3, -1.0 + eps, 1.0 - eps))
        a = g.l1 + g.l2 * torch.cos(q3)
        b = g.l2 * torch.sin(q3)
        q2 = torch.atan2(-dx, -vz) - torch.atan2(b, a)
        q2 = g.thigh_low + torch.remainder(q2 - g.thigh_low, 2.0 * math.pi)
        return torch.stack((q1, q2, q3), dim=-1).reshape(*feet.shape[:-2], 12)

    def ik_velocity(self, q: torch.Tensor, v_feet: torch.Tensor) -> torch.Tensor:
        """Joint velocities (..., 12) = J(q)^-1 v_feet for foot velocities (..., 4, 3) (paper eq. 6).

        J is invertible away from a straight knee and from a foot on the hip axis; there the result is not finite.
        """
        sol = torch.linalg.solve_ex(self.jacobian(q), v_feet.unsqueeze(-1)).result
        return sol.reshape(*q.shape[:-1], 12)


# --------------------------------------------------------------------------------------------------------------
# the paper's IK pose targets (Table I joint-angle terms)
# --------------------------------------------------------------------------------------------------------------


@dataclasses.dataclass
class IKTargetsCfg:
    """Body-frame foot positions whose IK gives the paper's aerial / pre-landing / landing joint targets.

    Each is (left-front, left-rear) foot (x, y, z) [m]; right legs mirror y. The defaults are Go2's
    (``docs/notes/sources.md`` §S5, §S11 #4); :meth:`for_robot` gives any robot's from its spec
    (``robots/<robot>/robot.py``).
    """

    aerial: FeetXYZ = GO2.aerial_feet
    """Tucked feet in flight: docs/notes/sources.md §S5 row A (authors' ``_reward_tracking_air_angle``)."""
    pre_landing: FeetXYZ = GO2.pre_landing_feet
    """Extended stance feet before touch-down: docs/notes/sources.md §S5 row D (authors' ``rel_foot_pos``)."""
    landing: FeetXYZ | None = None
    """None: use the default pose q^ (docs/notes/sources.md §S11 #4), which is what the authors' stance terms pull
    to."""
    hip_override: float | None = GO2.ik_hip_angle
    """Constant hip angle (left +, right -) replacing the IK hip, as the authors did (docs/notes/sources.md §S5)."""

    @classmethod
    def for_robot(cls, name: str) -> IKTargetsCfg:
        """The targets a robot's spec declares (``"go2"``, ``"aliengo"``)."""
        spec = get_robot(name)
        return cls(aerial=spec.aerial_feet, pre_landing=spec.pre_landing_feet, hip_override=spec.ik_hip_angle)


@functools.lru_cache(maxsize=8)
def _leg_kinematics(spec: RobotSpec) -> LegKinematics:
    return LegKinematics.from_spec(spec)


def ik_pose_targets(
    spec: RobotSpec, front_foot_xyz: Vec3, rear_foot_xyz: Vec3, hip_override: float | None = None
) -> tuple[float, ...]:
    """12 joint angles (policy order) putting the feet at the given left-leg positions, right legs mirrored.

    With ``hip_override`` the hips are fixed to +value (left) / -value (right) and thigh/calf are solved for
    that hip angle (see :meth:`LegKinematics.ik`). Computed once in float64.
    """
    feet = []
    for leg in LEGS:
        x, y, z = front_foot_xyz if leg[0] == "F" else rear_foot_xyz
        feet.append((x, y if leg[1] == "L" else -y, z))
    p = torch.tensor([feet], dtype=torch.float64)
    hip = None
    if hip_override is not None:
        hip = torch.tensor([[hip_override if leg[1] == "L" else -hip_override for leg in LEGS]], dtype=torch.float64)
    return tuple(float(v) for v in _leg_kinematics(spec).ik(p, hip=hip)[0])


def phase_pose_targets(spec: RobotSpec, cfg: IKTargetsCfg) -> dict[str, tuple[float, ...]]:
    """Joint targets for ``"aerial"``, ``"pre_landing"`` and ``"landing"`` (default pose when ``cfg.landing`` is
    None)."""
    out = {
        "aerial": ik_pose_targets(spec, *cfg.aerial, hip_override=cfg.hip_override),
        "pre_landing": ik_pose_targets(spec, *cfg.pre_landing, hip_override=cfg.hip_override),
    }
    out["landing"] = (
        tuple(spec.default_joint_pos)
        if cfg.landing is None
        else ik_pose_targets(spec, *cfg.landing, hip_override=cfg.hip_override)
    )
    return out
