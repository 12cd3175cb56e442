"""Domain randomisation (Table II) by its physical effect: what the robot feels, not the arrays DR wrote.

Each test measures the physics (torques, joint response, contact forces, slip) and compares it with values
computed by hand from the drawn parameters; each switch off must leave every env the same.
"""

from __future__ import annotations

import dataclasses
import math

import pytest
import torch

from omninet_gym import make_cfg, make_env
from omninet_gym.config import DomainRandCfg

G = 9.81


def _env(n: int, seed: int = 0, motor: str = "dcmotor", **switches: bool):
    """A play env (no noise) with only the named randomisations switched on."""
    cfg = make_cfg("jump", "go2", play=True)
    cfg.motor = motor
    cfg.randomization = dataclasses.replace(cfg.randomization, **switches)
    return make_env("jump", "go2", num_envs=n, seed=seed, cfg=cfg)


def _hold(env, qvel_joints: torch.Tensor | None = None) -> None:
    """Every env at the home pose in the air (no contact), joints at rest or at ``qvel_joints`` (n, 12)."""
    n = env.num_envs
    qpos = env.default_qpos.expand(n, -1).clone()
    qpos[:, 2] = 1.0
    qvel = torch.zeros(n, env.model.nv)
    if qvel_joints is not None:
        qvel[:, 6:] = qvel_joints
    env.write_state(torch.arange(n), qpos, qvel)


def _torque_after_one_substep(env, targets: torch.Tensor) -> torch.Tensor:
    """Torque the motors deliver in the first substep towards ``targets`` (computed at the state written)."""
    env.backend.step(targets, 1, None)
    return env.backend.state().joint_torque


def _settle(env, seconds: float = 1.5):
    for _ in range(round(seconds / env.step_dt)):
        env.step(torch.zeros(env.num_envs, 12))
    return env.state


@pytest.mark.parametrize("motor", ["dcmotor", "ideal"])
def test_motor_strength_scales_the_torque_at_a_fixed_error_and_speed(motor):
    """tau = s (kp e - kd w) below saturation, in both parts of the PD law; no effect when switched off."""
    kp, kd = 40.0, 1.2
    on = _env(8, seed=3, motor=motor, motor_strength=True)
    s = on.randomizer.motor_strength
    assert s.std() > 0.02 and s.min() >= 0.9 and s.max() <= 1.1
    e, w = 0.05, 1.5  # small error and speed: far below every torque limit
    _hold(on)
    tau = _torque_after_one_substep(on, on.default_joint_pos + e)
    torch.testing.assert_close(tau, s * kp * e, rtol=2e-4, atol=1e-5)
    _hold(on, torch.full((8, 12), w))
    tau = _torque_after_one_substep(on, on.default_joint_pos.expand(8, 12))
    torch.testing.assert_close(tau, -s * kd * w, rtol=2e-3, atol=1e-4)
    off = _env(8, seed=3, motor=motor)
    _hold(off)
    tau = _torque_after_one_substep(off, off.default_joint_pos + e)
    torch.testing.assert_close(tau, torch.full_like(tau, kp * e), rtol=2e-4, atol=1e-5)


def test_motor_strength_scales_the_whole_torque_speed_line():
    """dcmotor: a stronger motor has a proportionally higher line and the same no-load speed."""
    env = _env(8, seed=4, motor_strength=True)
    s = env.randomizer.motor_strength
    w = torch.tensor([10.0, 10.0, 12.0] * 4).expand(8, 12)  # hip/thigh 10 rad/s, calf 12 rad/s, driving
    _hold(env, w)
    # targets at the upper joint limits: the PD demand exceeds the line (calf: 40 * 0.66 - 1.2 * 12 > 10.7 N m)
    tau = _torque_after_one_substep(env, env.joint_range[:, 1].expand(8, 12))
    line = torch.tensor([23.7 * (1 - 10 / 30.1), 23.7 * (1 - 10 / 30.1), 45.43 * (1 - 12 / 15.70)] * 4)
    torch.testing.assert_close(tau, s * line, rtol=0.02, atol=0.0)


def test_actuation_delay_lags_the_joint_response_by_the_drawn_substeps():
    """A delayed env at 4 substeps per step follows exactly an undelayed one whose new target arrives d
    substeps late; d = 0 is the immediate response."""
    env = _env(4, actuation_delay=True)
    env.randomizer.cfg.actuation_delay_range_s = (0.0, 0.004)
    d = torch.tensor([0, 1, 2, 0])
    _hold(env)
    old, new = env.default_joint_pos.expand(4, 12), env.default_joint_pos + torch.tensor([0.0, 0.4, -0.4] * 4)
    b = env.backend
    b.step(new, 4, d)  # envs 0-2 with their delays
    delayed = b.state().qpos[:3]
    for k in range(3):  # env k replayed substep by substep: old target for d[k] substeps, then the new one
        _hold(env)
        for sub in range(4):
            b.step(old if sub < int(d[k]) else new, 1, None)
        torch.testing.assert_close(b.state().qpos[k], delayed[k], atol=1e-9, rtol=0)
    # and the delay made a difference: env 2 moved less than env 0 in the first step
    move = (delayed[:, 7:] - old[:3]).abs().sum(dim=1)
    assert move[2] < 0.8 * move[0]


def test_drawn_delays_cover_the_range_and_off_means_none():
    env = _env(64, seed=2, actuation_delay=True)
    assert set(env.randomizer.delay_substeps.unique().tolist()) == {0, 1}  # 0-4 ms at 5 ms substeps
    assert not _env(4).randomizer.uses_delay


def test_payload_changes_the_weight_on_the_feet():
    """Standing still, the vertical ground force is the robot's weight: 15.019 kg + the drawn payload."""
    env = _env(8, seed=1, payload=True)
    s = _settle(env)
    mass = s.foot_force[..., 2].abs().sum(dim=1) / G
    torch.testing.assert_close(mass, 15.019 + env.randomizer.payload, rtol=0.01, atol=0.0)
    off = _settle(_env(8, seed=1))
    mass = off.foot_force[..., 2].abs().sum(dim=1) / G
    torch.testing.assert_close(mass, torch.full_like(mass, 15.019), rtol=0.01, atol=0.0)


def _centre_of_pressure_x(s) -> torch.Tensor:
    """Body-x of the ground-force centre of pressure, relative to the base (= the CoM's projection at rest)."""
    f = s.foot_force[..., 2].abs()
    x = s.foot_pos_w[..., 0] - s.base_pos[:, None, 0]
    return (f * x).sum(dim=1) / f.sum(dim=1)


def test_com_shift_moves_the_centre_of_pressure():
    """Standing still, the centre of pressure sits under the CoM: it moves with the drawn x shift."""
    on = _env(8, seed=7, com_shift=True)
    shift = on.randomizer.com_shift[:, 0]
    cop_on = _centre_of_pressure_x(_settle(on))
    cop_off = _centre_of_pressure_x(_settle(_env(8, seed=7)))
    base_share = on.model.body_mass[on.backend.index.base_body_id] / 15.019  # only the base's CoM moves
    torch.testing.assert_close(cop_on - cop_off, shift * base_share, atol=4e-3, rtol=0.0)
    assert torch.allclose(cop_off, cop_off[:1].expand_as(cop_off), atol=1e-5)


def test_friction_changes_how_far_a_pushed_robot_slides():
    """Pushed sideways at 1.5 m/s while standing, low-friction robots slide their feet further."""
    n = 16
    env = _env(n, seed=0, friction=True)
    mu = env.randomizer.friction
    _settle(env, 1.0)
    feet0 = env.state.foot_pos_w[..., 1].clone()
    env.backend.set_base_velocity(torch.arange(n), torch.tensor([[0.0, 1.5]]).expand(n, 2))
    for _ in range(10):
        env.step(torch.zeros(n, 12))
    slip = (env.state.foot_pos_w[..., 1] - feet0).abs().mean(dim=1)
    corr = torch.corrcoef(torch.stack([mu, slip]))[0, 1]
    assert corr < -0.6, (mu, slip)
    assert slip[mu.argmin()] > 2 * slip[mu.argmax()]


def test_every_switch_off_leaves_every_env_the_same():
    """With randomisation off (``play``), every env's physics is identical."""
    env = _env(4)
    r = env.randomizer
    assert not r.uses_delay and torch.equal(r.motor_strength, torch.ones(4, 12))
    s = _settle(env, 0.5)
    for t in (s.base_pos[:, 2], s.foot_force[..., 2], s.joint_pos):
        assert torch.allclose(t, t[:1].expand_as(t), atol=1e-6)
    assert DomainRandCfg().payload  # the training default has them on (see the tests above for their effects)


def test_initial_state_noise():
    env = make_env("jump", "go2", num_envs=64, seed=0)
    q = env.state.joint_pos / env.default_joint_pos
    lo, hi = env.joint_range[:, 0], env.joint_range[:, 1]
    assert (env.state.joint_pos >= lo - 1e-6).all() and (env.state.joint_pos <= hi + 1e-6).all()
    inside = (env.default_joint_pos * 0.5 > lo) & (env.default_joint_pos * 1.5 < hi)
    assert q[:, inside].std() > 0.1
    assert env.state.base_lin_vel_w.abs().max() <= 0.5 + 1e-5


def test_env_step_applies_each_envs_drawn_delay():
    """Through env.step: each env's drawn delay reaches the physics (the same state as a backend replay with that
    delay), and envs with different delays end in different states."""
    env = _env(2, actuation_delay=True)
    env.randomizer.delay_substeps[:] = torch.tensor([0, 2])
    _hold(env)
    action = torch.tensor([0.0, 1.6, -1.6] * 4).expand(2, 12)
    env.step(action)
    stepped = env.backend.state().qpos.clone()
    targets = env.default_joint_pos + env.cfg.actions.scale * action
    targets = torch.maximum(torch.minimum(targets, env.joint_range[:, 1]), env.joint_range[:, 0])
    _hold(env)
    env.backend.step(targets, env.cfg.sim.decimation, torch.tensor([0, 2]))
    torch.testing.assert_close(stepped, env.backend.state().qpos, atol=1e-9, rtol=0)
    assert (stepped[0, 7:] - stepped[1, 7:]).abs().max() > 1e-3


def test_landing_starts_fall_from_above_and_only_in_their_share():
    """``landing_start_fraction``: that share of resets starts raised and falling (the trot partner's hand-over
    states); the rest start as usual; the trot task has them, its evaluation does not."""
    from omninet_rl.evaluation import eval_env_cfg

    assert make_cfg("trot", "go2").randomization.landing_start_fraction == 0.3
    assert make_cfg("jump", "go2").randomization.landing_start_fraction == 0.0
    assert eval_env_cfg("trot", "go2", randomize=True).randomization.landing_start_fraction == 0.0
    cfg = make_cfg("trot", "go2")
    cfg.randomization = dataclasses.replace(cfg.randomization, landing_start_fraction=0.5, init_base_velocity=0.0)
    env = make_env("trot", "go2", num_envs=200, seed=3, cfg=cfg)
    env.reset()
    vz, h = env.state.base_lin_vel_w[:, 2], env.state.base_height
    falling = vz < -0.3
    assert 0.35 < falling.float().mean() < 0.65
    assert (vz[falling] > -2.6).all() and (vz[~falling].abs() < 1e-3).all()
    assert h[falling].mean() > h[~falling].mean() + 0.03


def test_stand_pose_starts_begin_at_rest_in_the_stand_and_hold_it(monkeypatch):
    """``stand_pose_start_fraction``: that share of resets starts at rest in the robot's straight-legged stand, the
    previous action the one that holds it; the other starts keep their noise; a robot without a stand pose refuses."""
    from omninet_robots import GO2

    cfg = make_cfg("jump", "go2")
    assert cfg.randomization.stand_pose_start_fraction == 0.0
    cfg.randomization = dataclasses.replace(cfg.randomization, stand_pose_start_fraction=0.5)
    env = make_env("jump", "go2", num_envs=200, seed=3, cfg=cfg)
    env.reset()
    stand = (env.action != 0).any(dim=1)  # the stand-pose starts (every other start's previous action is 0)
    assert 0.35 < stand.float().mean() < 0.65
    pose = torch.tensor(GO2.stand_joint_pos)
    q = env.state.joint_pos
    assert ((q[stand] / pose - 1).abs() < 0.051).all() and ((q[~stand] / pose - 1).abs() > 0.06).any()
    assert env.state.base_lin_vel_w[stand].abs().max() < 1e-3 and env.state.base_lin_vel_w[~stand].abs().max() > 0.1
    held = env.default_joint_pos + env.cfg.actions.scale * env.action
    torch.testing.assert_close(held[stand], q[stand], atol=1e-5, rtol=0)
    assert torch.equal(env.last_action, env.action)
    assert (env.state.base_height[stand] - 0.41).abs().max() < 0.03  # feet on the ground, not dropped
    env.close()
    from omninet_robots import ROBOTS

    monkeypatch.setitem(ROBOTS, "aliengo", dataclasses.replace(ROBOTS["aliengo"], stand_joint_pos=None))
    cfg = make_cfg("jump", "aliengo")
    cfg.randomization = dataclasses.replace(cfg.randomization, stand_pose_start_fraction=0.01)
    with pytest.raises(ValueError, match="stand_joint_pos"):
        make_env("jump", "aliengo", num_envs=1, cfg=cfg)
    for bad in ({"stand_pose_start_fraction": 1.5}, {"stand_pose_scale": (1.1, 0.9)}):
        cfg = make_cfg("jump", "go2")
        cfg.randomization = dataclasses.replace(cfg.randomization, **bad)
        with pytest.raises(ValueError, match="stand_pose"):
            make_env("jump", "go2", num_envs=1, cfg=cfg)


@pytest.mark.parametrize("yaw_range", [0.0, math.pi])
def test_rough_ground_spawns_spread_out_and_standing_on_the_bumps(yaw_range):
    """On rough ground episodes start at x, y drawn over ``TerrainCfg.spawn_spread`` (different bumps per env),
    each with its lowest foot on the ground under it and no foot inside a bump; on flat ground every env starts
    at the origin, the home pose at its keyframe height less the keyframe's gap under the feet."""
    cfg = make_cfg("jump", "go2", play=True)
    cfg.terrain = dataclasses.replace(cfg.terrain, type="rough", roughness=0.15, spawn_spread=3.0)
    cfg.randomization = dataclasses.replace(cfg.randomization, init_yaw_range=yaw_range)  # the feet turn with it
    env = make_env("jump", "go2", num_envs=128, seed=3, cfg=cfg)
    env.reset()
    xy = env.state.base_pos[:, :2]
    assert float(xy.abs().max()) <= 3.0 and float(xy.std(dim=0).min()) > 1.0
    ground = env.terrain(xy)
    assert float(ground.max() - ground.min()) > 0.05  # the envs stand on different heights of the bumps
    feet = env.state.foot_pos_w
    clearance = feet[:, :, 2] - env.terrain(feet[:, :, :2]) - env.robot.foot_radius  # sphere bottoms
    assert float(clearance.min()) > 2e-3 - 1e-4  # none inside a bump: the lowest 2 mm above the ground under it
    assert float(clearance.min(dim=1).values.max()) < 2e-3 + 1e-4  # and no drop
    flat = make_env("jump", "go2", num_envs=4, seed=3, cfg=make_cfg("jump", "go2", play=True))
    flat.reset()
    assert float(flat.state.base_pos[:, :2].abs().max()) == 0.0
    gap = float(flat.state.foot_pos_w[0, :, 2].min()) - flat.robot.foot_radius
    assert abs(gap - 0.002) < 1e-4  # the spawn margin


@pytest.mark.parametrize("terrain", ["flat", "rough"])
def test_spawns_with_joint_noise_start_on_their_feet(terrain):
    """The initial joint noise (``init_joint_scale`` 0.5-1.5) moves the feet up to 10 cm from the home pose; each
    spawn is moved until the lowest foot sphere of its drawn pose sits on the ground under it. At the home height
    a foot started inside a 4 cm bump and the contact solver threw it out: 64 of 400 robots holding the home pose
    tipped over within 0.6 s, half of them within 0.3 s (3-9 of 400 on flat ground); tucked legs dropped from up to
    15 cm."""
    cfg = make_cfg("jump", "go2")
    cfg.terrain = dataclasses.replace(cfg.terrain, type=terrain, roughness=0.04)
    env = make_env("jump", "go2", num_envs=128, seed=5, cfg=cfg)
    env.reset()
    s = env.state
    clearance = s.foot_pos_w[:, :, 2] - env.terrain(s.foot_pos_w[:, :, :2]) - env.robot.foot_radius
    assert abs(float(clearance.min(dim=1).values.min()) - 2e-3) < 1e-4  # every lowest foot 2 mm above the ground
    assert abs(float(clearance.min(dim=1).values.max()) - 2e-3) < 1e-4
    assert float(clearance.max()) > 0.02  # the drawn poses differ: other feet higher
    fell = torch.zeros(128, dtype=torch.bool)
    for _ in range(15):  # 0.3 s
        _, _, terminated, _, _ = env.step(torch.zeros(128, 12))
        fell |= terminated.bool()
    assert int(fell.sum()) == 0


def test_stand_starts_at_rest_only_fall_on_stand_pose_starts():
    """``stand_starts_at_rest_only``: stand starts are drawn only among the episodes that begin at rest in the
    stand, so a spawn with a stand command keeps its drawn command; with no stand-pose starts there are none."""
    cfg = make_cfg("jump", "go2")
    cfg.randomization = dataclasses.replace(cfg.randomization, stand_pose_start_fraction=0.5)
    cfg.commands = dataclasses.replace(cfg.commands, stand_start_probability=1.0, stand_starts_at_rest_only=True)
    env = make_env("jump", "go2", num_envs=200, seed=4, cfg=cfg)
    env.reset()
    stand = (env.action != 0).any(dim=1)
    started = env.commands.stand_until > 0
    assert torch.equal(started, stand) and 0.35 < stand.float().mean() < 0.65
    env.close()
    cfg.randomization = dataclasses.replace(cfg.randomization, stand_pose_start_fraction=0.0)
    env = make_env("jump", "go2", num_envs=50, seed=4, cfg=cfg)
    env.reset()
    assert not (env.commands.stand_until > 0).any()
    env.close()
