"""Leg kinematics against MuJoCo, the pytorch-kinematics chain and the authors' IK numbers."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import pytorch_kinematics.mjcf as pk_mjcf
import torch
from omninet_robots import ALIENGO, FOOT_NAMES, GO2, JOINT_NAMES, RobotSpec

from omninet_gym.mdp.kinematics import (
    IKTargetsCfg,
    LegKinematics,
    build_chain,
    ik_pose_targets,
    phase_pose_targets,
)

SPECS = [GO2, ALIENGO]

# (hip x, hip y, hip->thigh lateral offset, L1, L2) from the URDFs (docs/notes/sources.md §S5, §S9)
KNOWN_GEOMETRY = {"go2": (0.1934, 0.0465, 0.0955, 0.213, 0.213), "aliengo": (0.2399, 0.051, 0.083, 0.25, 0.25)}


@pytest.fixture(scope="module", params=SPECS, ids=lambda s: s.name)
def spec(request: pytest.FixtureRequest) -> RobotSpec:
    return request.param


@pytest.fixture(scope="module")
def kin(spec: RobotSpec) -> LegKinematics:
    return LegKinematics.from_spec(spec)


@pytest.fixture(scope="module")
def mj(spec: RobotSpec) -> tuple[mujoco.MjModel, mujoco.MjData]:
    m = mujoco.MjModel.from_xml_path(str(spec.scene_path()))
    return m, mujoco.MjData(m)


def sample_q(m: mujoco.MjModel, n: int, seed: int = 0) -> np.ndarray:
    """Uniform joint angles (n, 12) within the compiled model's joint ranges."""
    rng = np.random.default_rng(seed)
    rng_lo_hi = np.array([m.jnt_range[m.joint(name).id] for name in JOINT_NAMES])
    return rng.uniform(rng_lo_hi[:, 0], rng_lo_hi[:, 1], size=(n, 12))


def set_pose(m: mujoco.MjModel, d: mujoco.MjData, q: np.ndarray) -> None:
    """Base at the origin with identity orientation, joints = q, then kinematics."""
    d.qpos[:] = 0.0
    d.qpos[3] = 1.0
    for name, value in zip(JOINT_NAMES, q):
        d.qpos[m.jnt_qposadr[m.joint(name).id]] = value
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)


def on_branch(kin: LegKinematics, q: torch.Tensor, margin: float = 0.02) -> torch.Tensor:
    """Rows whose four feet are >= margin below the hip axis and inside the IK reach (well-conditioned IK)."""
    ql = q.reshape(-1, 4, 3).double()
    l1, l2 = kin.thigh_length, kin.calf_length
    vz = -l1 * torch.cos(ql[..., 1]) - l2 * torch.cos(ql[..., 1] + ql[..., 2])  # thigh-frame foot z
    reach = torch.linalg.vector_norm(kin.fk(q.double()) - kin.hip_pos, dim=-1)
    ok = (vz < -margin) & (reach < kin.max_reach * (l1 + l2) - 1e-3)
    return ok.all(dim=-1)


def test_geometry_read_from_chain(spec: RobotSpec, kin: LegKinematics) -> None:
    hx, hy, lat, l1, l2 = KNOWN_GEOMETRY[spec.name]
    fx = torch.tensor([1.0, 1.0, -1.0, -1.0], dtype=torch.float64)
    sy = torch.tensor([1.0, -1.0, 1.0, -1.0], dtype=torch.float64)
    torch.testing.assert_close(kin.hip_pos, torch.stack((hx * fx, hy * sy, 0 * fx), dim=-1), atol=1e-6, rtol=0)
    torch.testing.assert_close(kin.lateral, lat * sy, atol=1e-6, rtol=0)
    torch.testing.assert_close(kin.thigh_length, torch.full((4,), l1, dtype=torch.float64), atol=1e-6, rtol=0)
    torch.testing.assert_close(kin.calf_length, torch.full((4,), l2, dtype=torch.float64), atol=1e-6, rtol=0)


def test_chain_build_leaves_pk_untouched(spec: RobotSpec) -> None:
    before = pk_mjcf.JOINT_TYPE_MAP
    chain = build_chain(spec.robot_path)
    assert pk_mjcf.JOINT_TYPE_MAP is before  # the int re-keying is scoped to the build
    assert list(chain.get_joint_parameter_names()) == list(JOINT_NAMES)
    assert chain.dtype == torch.float64


def test_fk_matches_mujoco_and_chain(kin: LegKinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    m, d = mj
    q = sample_q(m, 200, seed=1)
    ref = np.empty((len(q), 4, 3))
    sites = [m.site(name).id for name in FOOT_NAMES]
    for i, qi in enumerate(q):
        set_pose(m, d, qi)
        ref[i] = d.site_xpos[sites]
    qt = torch.from_numpy(q)
    feet = kin.fk(qt)
    assert feet.dtype == torch.float64 and feet.shape == (200, 4, 3)
    np.testing.assert_allclose(feet.numpy(), ref, atol=1e-6, rtol=0)
    np.testing.assert_allclose(kin.fk_chain(qt).numpy(), ref, atol=1e-6, rtol=0)
    # leading batch dims and float32 pass through
    assert kin.fk(qt.float().reshape(4, 50, 12)).shape == (4, 50, 4, 3)


def test_jacobian_matches_mujoco(kin: LegKinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    m, d = mj
    q = sample_q(m, 100, seed=2)
    jac = kin.jacobian(torch.from_numpy(q)).numpy()
    jacp = np.empty((3, m.nv))
    for i, qi in enumerate(q):
        set_pose(m, d, qi)
        for leg, site in enumerate(FOOT_NAMES):
            mujoco.mj_jacSite(m, d, jacp, None, m.site(site).id)
            dofs = [m.jnt_dofadr[m.joint(n).id] for n in JOINT_NAMES[3 * leg : 3 * leg + 3]]
            np.testing.assert_allclose(jac[i, leg], jacp[:, dofs], atol=1e-6, rtol=0)


def test_ik_inverts_fk_float32(kin: LegKinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    q = torch.from_numpy(sample_q(mj[0], 30000, seed=3))
    q = q[on_branch(kin, q)]
    assert len(q) > 2000
    q32 = q.float()
    q_ik = kin.ik(kin.fk(q32))
    assert q_ik.dtype == torch.float32
    assert (q_ik - q32).abs().max().item() < 1e-5
    q_ik64 = kin.ik(kin.fk(q))
    assert (q_ik64 - q).abs().max().item() < 1e-9


def test_ik_branch_and_reach_clamp(kin: LegKinematics) -> None:
    far = kin.hip_pos + torch.tensor([0.05, 0.0, -2.0], dtype=torch.float64)  # far below every hip
    far = far.unsqueeze(0).requires_grad_(True)
    q = kin.ik(far)
    reach = torch.linalg.vector_norm(kin.fk(q.detach()) - kin.hip_pos, dim=-1)
    torch.testing.assert_close(reach, kin.max_reach * (kin.thigh_length + kin.calf_length).unsqueeze(0))
    assert (q.reshape(4, 3)[:, 2] < 0).all()  # knee bent backwards
    q.sum().backward()
    assert far.grad is not None and torch.isfinite(far.grad).all()


def test_ik_velocity_inverts_jacobian(kin: LegKinematics, mj: tuple[mujoco.MjModel, mujoco.MjData]) -> None:
    q = torch.from_numpy(sample_q(mj[0], 4000, seed=4))
    q = q[on_branch(kin, q)]
    v = torch.randn(len(q), 4, 3, dtype=torch.float64, generator=torch.Generator().manual_seed(0))
    qdot = kin.ik_velocity(q, v)
    assert qdot.shape == q.shape
    back = (kin.jacobian(q) @ qdot.reshape(-1, 4, 3, 1)).squeeze(-1)
    torch.testing.assert_close(back, v, atol=1e-9, rtol=0)


def test_go2_aerial_targets_vs_authors() -> None:
    """docs/notes/sources.md §S5 row A with the hip overridden to ±0.04.

    The authors solve thigh/calf with the exact IK hip (here ±0.0136) and then overwrite the hip, so their
    thigh/calf belong to a different leg plane and FK of their angles misses the target by ~2.4 mm in z as well.
    Our ``ik_pose_targets`` solves thigh/calf for the hip actually used: the foot lands on the target's
    projection onto that leg plane (closest reachable point), and the angles differ from the authors' by
    up to 0.013 rad.
    """
    authors_front, authors_rear = (0.04, 1.166, -2.434), (0.04, 1.686, -2.319)
    front, rear = IKTargetsCfg().aerial
    # 1) the authors' numbers are our exact IK's thigh/calf with the hip overwritten
    exact = ik_pose_targets(GO2, front, rear)
    np.testing.assert_allclose(exact[1:3], authors_front[1:], atol=1e-3)
    np.testing.assert_allclose(exact[7:9], authors_rear[1:], atol=1e-3)
    # 2) with the override: hips as given, thigh/calf close to the authors'
    q = ik_pose_targets(GO2, front, rear, hip_override=0.04)
    np.testing.assert_allclose(q[0:3], authors_front, atol=1.5e-2)
    np.testing.assert_allclose(q[6:9], authors_rear, atol=1.5e-2)
    np.testing.assert_allclose(q[3:6], (-0.04, q[1], q[2]), atol=1e-12)  # right legs mirror
    # 3) ...and ours is the closest reachable foot: the miss is normal to the leg plane and smaller than theirs
    kin = LegKinematics.from_spec(GO2)
    mirror = [front, (front[0], -front[1], front[2]), rear, (rear[0], -rear[1], rear[2])]
    target = torch.tensor([mirror], dtype=torch.float64)
    ours = torch.tensor([q], dtype=torch.float64)
    theirs = torch.tensor([exact], dtype=torch.float64)
    theirs[0, 0::3] = ours[0, 0::3]
    miss = kin.fk(ours)[0] - target[0]
    hip = ours[0, 0::3]
    normal = torch.stack((torch.zeros_like(hip), torch.cos(hip), torch.sin(hip)), dim=-1)  # Rx(hip) e_y
    in_plane = miss - (miss * normal).sum(-1, keepdim=True) * normal
    assert in_plane.abs().max().item() < 1e-12
    assert (miss.norm(dim=-1) < (kin.fk(theirs)[0] - target[0]).norm(dim=-1)).all()


def test_phase_targets_defaults(spec: RobotSpec) -> None:
    cfg = IKTargetsCfg.for_robot(spec.name)
    targets = phase_pose_targets(spec, cfg)
    assert cfg.hip_override is not None
    assert targets["landing"] == tuple(spec.default_joint_pos)
    lo_hi = mujoco.MjModel.from_xml_path(str(spec.scene_path()))
    for name in ("aerial", "pre_landing"):
        q = np.array(targets[name])
        assert q.shape == (12,)
        assert np.allclose(q[0::3], [cfg.hip_override, -cfg.hip_override] * 2)
        for value, joint in zip(q, JOINT_NAMES):
            lo, hi = lo_hi.jnt_range[lo_hi.joint(joint).id]
            assert lo <= value <= hi, (name, joint, value)
    if spec.name == "aliengo":  # the stance target is FK of the default pose, whose hip equals the override
        np.testing.assert_allclose(targets["pre_landing"], spec.default_joint_pos, atol=5e-3)
    with pytest.raises(ValueError):
        IKTargetsCfg.for_robot("spot")
