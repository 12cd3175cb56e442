"""Each observation slice against MuJoCo's own state on a hand-set pose."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest
import torch
from omninet_robots import FOOT_NAMES

from omninet_gym.mdp.observations import ESTIMATE_LAYOUT, POLICY_LAYOUT, layout_slices

P = layout_slices(POLICY_LAYOUT)
E = layout_slices(ESTIMATE_LAYOUT)


def _hand_pose(env):
    """A tilted, yawed, moving robot in the air with bent joints (one env), and the same state in a plain MjData."""
    roll, pitch, yaw = 0.2, -0.15, 0.7
    cr, sr, cp, sp, cy, sy = (
        math.cos(roll / 2),
        math.sin(roll / 2),
        math.cos(pitch / 2),
        math.sin(pitch / 2),
        math.cos(yaw / 2),
        math.sin(yaw / 2),
    )
    quat = [
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    ]
    q = np.array(env.robot.default_joint_pos) + np.linspace(-0.2, 0.25, 12)
    qpos = np.concatenate([[0.3, -0.2, 0.55], quat, q])
    qvel = np.concatenate([[0.4, -0.3, 0.8], [0.5, -0.7, 1.1], np.linspace(-2, 3, 12)])
    return qpos, qvel


def test_policy_and_target_slices(quiet_env):
    env = quiet_env
    env.set_commands(torch.tensor([0.6, -0.3, 0.4, 0.55]))
    qpos, qvel = _hand_pose(env)
    obs = env.write_state(torch.tensor([0]), torch.tensor(qpos)[None], torch.tensor(qvel)[None])
    o = obs["policy"][0].double().numpy()
    m = env.model
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = qpos, qvel
    mujoco.mj_forward(m, d)
    R = d.xmat[m.body("base").id].reshape(3, 3)  # body -> world
    cfg = env.cfg.observations
    sl = lambda name: o[P[name][0] : P[name][1]]  # noqa: E731
    np.testing.assert_allclose(sl("base_ang_vel"), qvel[3:6] * cfg.ang_vel_scale, atol=1e-5)
    np.testing.assert_allclose(sl("projected_gravity"), R.T @ [0, 0, -1], atol=1e-5)
    np.testing.assert_allclose(sl("lin_vel_cmd"), [1.2, -0.6], atol=1e-6)
    np.testing.assert_allclose(sl("yaw_rate_cmd"), [0.1], atol=1e-6)
    np.testing.assert_allclose(sl("height_cmd"), [1.1], atol=1e-6)
    np.testing.assert_allclose(sl("joint_pos_rel"), qpos[7:] - np.array(env.robot.default_joint_pos), atol=1e-5)
    np.testing.assert_allclose(sl("joint_vel"), qvel[6:] * cfg.joint_vel_scale, atol=1e-5)
    np.testing.assert_allclose(sl("last_action"), np.zeros(12), atol=0)
    # estimator target: height, xy from spawn, foot heights, body-frame velocity
    t = obs["estimator_target"][0].double().numpy()
    np.testing.assert_allclose(t[E["base_height"][0]], qpos[2], atol=1e-5)
    np.testing.assert_allclose(t[slice(*E["base_xy"])], qpos[:2] - env.spawn_xy[0].numpy(), atol=1e-5)
    feet = [d.site_xpos[m.site(f).id][2] for f in FOOT_NAMES]
    np.testing.assert_allclose(t[slice(*E["foot_height"])], feet, atol=1e-5)
    np.testing.assert_allclose(t[slice(*E["base_lin_vel_b"])], R.T @ qvel[:3], atol=1e-5)
    # flat ground: every scan value encodes the base height
    scan = obs["height_scan"][0].numpy()
    assert scan.shape == (187,)
    np.testing.assert_allclose(scan, np.clip(qpos[2] - env.robot.nominal_height, -1, 1) * 5, atol=1e-5)


def test_history_order(quiet_env):
    """history = last 20 policy frames, oldest first, current last; filled with the first frame at reset."""
    env = quiet_env
    first = env.get_observations()
    h = first["history"].view(2, 20, 46)
    assert torch.equal(h[:, -1], first["policy"]) and torch.equal(h[:, 0], first["policy"])
    frames = [first["policy"]]
    for i in range(25):
        obs, *_ = env.step(torch.full((2, 12), 0.01 * i))
        frames.append(obs["policy"])
    h = obs["history"].view(2, 20, 46)
    for k in range(20):
        assert torch.equal(h[:, k], frames[-20 + k])
    assert torch.equal(obs["policy"][:, 34:46], torch.full((2, 12), 0.24))  # a_{t-1}: the action just applied


def test_rough_height_scan_is_yaw_aligned():
    from omninet_gym import make_cfg, make_env

    cfg = make_cfg("jump", "go2", play=True)
    cfg.terrain.type = "rough"
    cfg.terrain.roughness = 0.15
    env = make_env("jump", "go2", num_envs=1, cfg=cfg)
    qpos = env.default_qpos.clone()[None].double()
    qpos[0, :3] = torch.tensor([2.0, 1.0, 0.6], dtype=torch.float64)
    yaw = 0.9
    qpos[0, 3:7] = torch.tensor([math.cos(yaw / 2), 0, 0, math.sin(yaw / 2)])
    obs = env.write_state(torch.tensor([0]), qpos, torch.zeros(1, 18))
    scan = obs["height_scan"][0].view(17, 11)
    # point (i, j) sits at body (x_i, y_j) rotated by yaw; recompute the ground there with mj_ray
    m = env.model
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    for i, j in [(0, 0), (16, 10), (8, 5), (3, 9)]:
        bx, by = (i - 8) * 0.1, (j - 5) * 0.1
        wx = 2.0 + math.cos(yaw) * bx - math.sin(yaw) * by
        wy = 1.0 + math.sin(yaw) * bx + math.cos(yaw) * by
        gid = np.zeros(1, np.int32)
        dist = mujoco.mj_ray(m, d, np.array([wx, wy, 3.0]), np.array([0, 0, -1.0]), None, 1, 1, gid)
        ground = 3.0 - dist
        expected = np.clip(0.6 - env.robot.nominal_height - ground, -1, 1) * 5
        assert float(scan[i, j]) == pytest.approx(expected, abs=5e-3)


def test_estimator_xy_window_mode():
    """``estimator_xy="window"``: (x, y) = displacement over the 20-frame window, in the current heading frame."""
    from omninet_gym import make_cfg, make_env

    cfg = make_cfg("jump", "go2", play=True)
    cfg.observations.estimator_xy = "window"
    env = make_env("jump", "go2", num_envs=2, cfg=cfg)
    positions = [env.state.base_pos[:, :2].clone()]
    g = torch.Generator().manual_seed(0)
    for _ in range(30):
        obs, *_ = env.step(0.3 * torch.randn(2, 12, generator=g))
        positions.append(env.state.base_pos[:, :2].clone())
    d = positions[-1] - positions[-20]
    yaw = env.state.yaw
    expected = torch.stack([torch.cos(yaw) * d[:, 0] + torch.sin(yaw) * d[:, 1], -torch.sin(yaw) * d[:, 0] + torch.cos(yaw) * d[:, 1]], 1)
    torch.testing.assert_close(obs["estimator_target"][:, 1:3], expected, atol=1e-5, rtol=0)
    assert env.deployment_info()["estimate_xy_frame"] == "window"
