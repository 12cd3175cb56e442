"""The motor models: the vendor curve of ``unitree`` and the line of ``dcmotor`` against hand-computed values, the PD
law below them, motor strength scaling the whole curve, and rollouts in which no joint ever delivers more than its
motor allows."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch
from omninet_robots import GO2, MOTORS

from omninet_gym import make_env
from omninet_gym.sim.motors import apply_strength, motor_limits, motor_of


def _model(motor: str) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(GO2.scene_path("flat", motor)))


def _force(m: mujoco.MjModel, joint: int, w: float, target_offset: float | None = None) -> float:
    """Actuator force of ``joint`` (policy index) at joint speed ``w``: with its target ``target_offset`` from the
    home pose, or (None) the joint at its lower limit and its target at the upper one (a 1.9-5 rad error: the PD
    demand far beyond every motor limit)."""
    d = mujoco.MjData(m)
    d.qpos[:] = m.key_qpos[0]
    d.qpos[2] = 1.0
    d.qvel[6 + joint] = w
    d.ctrl[:] = d.qpos[7:]
    if target_offset is None:
        lo, hi = m.jnt_range[1 + joint]
        d.qpos[7 + joint], d.ctrl[joint] = lo, hi
    else:
        d.ctrl[joint] = d.qpos[7 + joint] + target_offset
    mujoco.mj_forward(m, d)
    return float(d.actuator_force[joint])


# (joint, speed [rad/s], expected torque [N m]) with the target at the far joint limit: saturated on the line
LINE = [
    (2, 0.0, 45.43),  # calf at stall
    (2, 5.0, 45.43 * (1 - 5.0 / 15.70)),  # 30.962
    (2, 10.0, 45.43 * (1 - 10.0 / 15.70)),  # 16.494
    (2, 15.0, 45.43 * (1 - 15.0 / 15.70)),  # 2.026
    (2, -5.0, 45.43),  # braking against the motion: capped at the stall torque
    (0, 15.0, 23.7 * (1 - 15.0 / 30.1)),  # hip: 11.889
    (1, 25.0, 23.7 * (1 - 25.0 / 30.1)),  # thigh: 4.016
]


@pytest.mark.parametrize(("joint", "w", "expected"), LINE)
def test_dcmotor_delivers_the_torque_speed_line_at_saturation(joint, w, expected):
    assert _force(_model("dcmotor"), joint, w) == pytest.approx(expected, rel=0.02, abs=0.02)


G = 45.43 / 23.7  # the calf's linkage ratio on the motor curve
# (joint, speed [rad/s], expected torque [N m]) on the vendor curve X1 13.5, X2 30, Y1 20.2 (calf: x G torque, / G speed)
CURVE = [
    (1, 0.0, 20.2),  # flat region at rest
    (1, 10.0, 20.2),  # flat region
    (1, 13.5, 20.2),  # knee
    (1, 20.0, 20.2 * (30.0 - 20.0) / (30.0 - 13.5)),  # falling segment: 12.242
    (0, 25.0, 20.2 * (30.0 - 25.0) / (30.0 - 13.5)),  # hip on the falling segment: 6.121
    (1, 29.9, 20.2 * (30.0 - 29.9) / (30.0 - 13.5)),  # just below no-load: 0.122
    (1, -20.0, 20.2),  # braking against the motion: the peak Y1 (the vendor's Y2 is not modelled)
    (2, 0.0, 20.2 * G),  # calf at rest: 38.721
    (2, 13.5 / G, 20.2 * G),  # calf knee at 7.043 rad/s
    (2, 10.0, 20.2 * G * (30.0 / G - 10.0) / ((30.0 - 13.5) / G)),  # calf falling segment: 25.418
    (2, -10.0, 20.2 * G),  # calf braking
]


@pytest.mark.parametrize(("joint", "w", "expected"), CURVE)
def test_unitree_delivers_the_vendor_curve_at_saturation(joint, w, expected):
    assert _force(_model("unitree"), joint, w) == pytest.approx(expected, rel=1e-3, abs=1e-3)


def test_unitree_gives_nothing_at_and_past_the_no_load_speed():
    m = _model("unitree")
    assert abs(_force(m, 1, 30.0)) < 1e-3 and abs(_force(m, 2, 30.0 / G)) < 1e-3
    assert _force(m, 1, 32.0) < 0.0  # past no-load the back-EMF brakes even at the full voltage


@pytest.mark.parametrize(("e", "w"), [(0.1, 1.0), (0.2, -3.0), (0.05, 0.0), (-0.1, 2.0)])
@pytest.mark.parametrize("motor", MOTORS)
def test_below_saturation_every_motor_is_the_pd_law(motor, e, w):
    """tau = 40 e - 1.2 w (paper II-B-2), the same for every motor model."""
    assert _force(_model(motor), 2, w, e) == pytest.approx(40 * e - 1.2 * w, abs=1e-6)


def test_ideal_motor_has_full_torque_at_any_speed():
    assert _force(_model("ideal"), 2, 15.0) == pytest.approx(45.43)
    assert _force(_model("ideal"), 1, 30.0) == pytest.approx(23.7)


def test_limits_read_from_the_model():
    lim = motor_limits(_model("dcmotor"))
    np.testing.assert_allclose(lim.stall_torque, [23.7, 23.7, 45.43] * 4)
    np.testing.assert_allclose(lim.peak_torque, [23.7, 23.7, 45.43] * 4)
    np.testing.assert_allclose(lim.no_load_speed, [30.1, 30.1, 15.70] * 4)
    np.testing.assert_allclose(lim.knee_speed, 0.0, atol=1e-9)
    assert motor_of(_model("ideal")) == "ideal" and np.isinf(motor_limits(_model("ideal")).no_load_speed).all()
    lo, hi = lim.torque_bounds(torch.tensor([[0.0, 0.0, 5.0] * 4]))
    assert float(hi[0, 2]) == pytest.approx(30.962, abs=1e-3) and float(lo[0, 2]) == pytest.approx(-45.43)
    u = motor_limits(_model("unitree"))
    assert u.motor == "unitree"
    np.testing.assert_allclose(u.knee_speed, [13.5, 13.5, 13.5 / G] * 4, rtol=1e-6)
    np.testing.assert_allclose(u.no_load_speed, [30.0, 30.0, 30.0 / G] * 4, rtol=1e-6)
    np.testing.assert_allclose(u.peak_torque, [20.2, 20.2, 20.2 * G] * 4, rtol=1e-6)
    np.testing.assert_allclose(u.stall_torque, [20.2 * 30 / 16.5, 20.2 * 30 / 16.5, 20.2 * G * 30 / 16.5] * 4,
                               rtol=1e-6)
    w = torch.tensor([[10.0, 20.0, 10.0] * 4])
    lo, hi = u.torque_bounds(w)
    np.testing.assert_allclose(hi[0, :3].numpy(), [20.2, 12.2424, 25.418], atol=2e-3)
    np.testing.assert_allclose(lo[0, :3].numpy(), [-20.2, -20.2, -20.2 * G], atol=2e-3)
    lo, hi = u.torque_bounds(-w)  # the mirror image
    np.testing.assert_allclose(lo[0, :3].numpy(), [-20.2, -12.2424, -25.418], atol=2e-3)


@pytest.mark.parametrize("motor", ["unitree", "dcmotor"])
def test_motor_strength_scales_the_whole_curve(motor):
    """A strength s: every torque of the curve x s, at the same knee and no-load speeds (module docstring)."""
    env = make_env("jump", "go2", num_envs=2, motor=motor)
    m = env.model
    field = env.backend.model_field
    factor = np.array([[1.0] * 12, [0.8] * 12])
    apply_strength(m, field, factor)
    gain, force = field("actuator_gainprm"), field("actuator_forcerange")
    for i, s in enumerate((1.0, 0.8)):
        mi = mujoco.MjModel.from_xml_path(str(GO2.scene_path("flat", motor)))
        mi.actuator_gainprm[:] = gain[i]
        mi.actuator_forcerange[:] = force[i]
        base = motor_limits(_model(motor))
        scaled = motor_limits(mi)
        assert scaled.motor == motor
        np.testing.assert_allclose(scaled.peak_torque, base.peak_torque * s, rtol=1e-9)
        np.testing.assert_allclose(scaled.stall_torque, base.stall_torque * s, rtol=1e-9)
        np.testing.assert_allclose(scaled.no_load_speed, base.no_load_speed, rtol=1e-9)
        np.testing.assert_allclose(scaled.knee_speed, base.knee_speed, rtol=1e-6, atol=1e-9)
        assert _force(mi, 1, 20.0) == pytest.approx(_force(_model(motor), 1, 20.0) * s, rel=1e-6)


@pytest.mark.parametrize("motor", ["unitree", "dcmotor"])
def test_no_joint_ever_exceeds_its_motor_in_a_violent_rollout(motor):
    """Random full-range targets for 2 s (8 robots, per substep): every torque within the curve (+1 % of peak)
    at the speed it was computed at, and both the flat region and the falling segment are reached."""
    m = _model(motor)
    lim = motor_limits(m)
    rng = np.random.default_rng(0)
    datas = [mujoco.MjData(m) for _ in range(8)]
    over, on_line, on_flat, on_slope = 0.0, 0, 0, 0
    knee = torch.from_numpy(lim.knee_speed)
    peak = torch.from_numpy(lim.peak_torque)
    for d in datas:
        d.qpos[:] = m.key_qpos[0]
        for step in range(100):
            if step % 5 == 0:
                d.ctrl[:] = rng.uniform(m.actuator_ctrlrange[:, 0], m.actuator_ctrlrange[:, 1])
            for _ in range(4):
                w = d.qvel[6:].copy()  # the speed the next step's torque is computed at
                mujoco.mj_step(m, d)
                tau = d.actuator_force.copy()
                lo, hi = lim.torque_bounds(torch.from_numpy(w))
                wt, taut = torch.from_numpy(w), torch.from_numpy(tau)
                over = max(over, float(((taut - hi) / peak).max()), float(((lo - taut) / peak).max()))
                at = lim.at_limit(wt, taut)
                along = (wt * taut > 0) & (wt.abs() > 0.5)  # saturated in the direction of motion
                on_line += int(at.sum())
                on_flat += int((at & along & (wt.abs() < knee) & (taut.abs() > 0.99 * peak)).sum())
                on_slope += int((at & along & (wt.abs() > knee + 0.5) & (taut.abs() < 0.98 * peak)).sum())
    assert over <= 0.01, f"a joint delivered {over:.1%} of its peak torque beyond the curve"
    assert on_line > 100, "the rollout should drive the motors onto their limits"
    assert on_slope > 20, f"the falling segment should be reached ({on_slope} substeps)"
    if motor == "unitree":
        assert on_flat > 20, f"the flat region should be reached ({on_flat} substeps)"


def test_go2_defaults_to_the_vendor_curve_and_reports_it():
    env = make_env("jump", "go2", num_envs=2)
    assert env.motor == "unitree" and env.motor_limits.motor == "unitree"
    info = env.deployment_info()["motor"]
    assert info["model"] == "unitree"
    assert info["X1"][:3] == pytest.approx([13.5, 13.5, 13.5 / G]) and info["X2"][:3] == pytest.approx([30, 30, 30 / G])
    assert info["Y1"][:3] == pytest.approx([20.2, 20.2, 20.2 * G]) and info["Y2"] == info["Y1"]
    line = make_env("jump", "go2", num_envs=2, motor="dcmotor").deployment_info()["motor"]
    assert line["model"] == "dcmotor" and line["X2"][2] == pytest.approx(15.70) and line["X1"][2] == pytest.approx(0)
    aliengo = make_env("jump", "aliengo", num_envs=2)
    assert aliengo.motor == "dcmotor"
    with pytest.raises(ValueError, match="no 'unitree' motor model"):
        make_env("jump", "aliengo", num_envs=2, motor="unitree")
    ideal = make_env("jump", "go2", num_envs=2, motor="ideal")
    assert ideal.deployment_info()["motor"]["no_load_speed"][2] is None
    with pytest.raises(ValueError, match="unknown motor"):
        make_env("jump", "go2", num_envs=2, motor="servo")
