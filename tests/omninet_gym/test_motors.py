"""The motor models: the torque-speed line of ``dcmotor`` against hand-computed values, the PD law below it, and
a rollout in which no joint ever delivers more than its motor allows."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import torch
from omninet_robots import GO2, MOTORS

from omninet_gym import make_env
from omninet_gym.motors import motor_limits, motor_of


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


@pytest.mark.parametrize(("e", "w"), [(0.1, 1.0), (0.2, -3.0), (0.05, 0.0), (-0.1, 2.0)])
@pytest.mark.parametrize("motor", MOTORS)
def test_below_saturation_both_motors_are_the_pd_law(motor, e, w):
    """tau = 40 e - 1.2 w (paper II-B-2), the same for both motor models."""
    assert _force(_model(motor), 2, w, e) == pytest.approx(40 * e - 1.2 * w, abs=1e-6)


def test_ideal_motor_has_full_torque_at_any_speed():
    assert _force(_model("ideal"), 2, 15.0) == pytest.approx(45.43)
    assert _force(_model("ideal"), 1, 30.0) == pytest.approx(23.7)


def test_limits_read_from_the_model():
    lim = motor_limits(_model("dcmotor"))
    np.testing.assert_allclose(lim.stall_torque, [23.7, 23.7, 45.43] * 4)
    np.testing.assert_allclose(lim.no_load_speed, [30.1, 30.1, 15.70] * 4)
    assert motor_of(_model("ideal")) == "ideal" and np.isinf(motor_limits(_model("ideal")).no_load_speed).all()
    lo, hi = lim.torque_bounds(torch.tensor([[0.0, 0.0, 5.0] * 4]))
    assert float(hi[0, 2]) == pytest.approx(30.962, abs=1e-3) and float(lo[0, 2]) == pytest.approx(-45.43)


def test_no_joint_ever_exceeds_its_motor_in_a_violent_rollout():
    """Random full-range targets for 2 s (8 robots, per substep): every torque within the line (+1 % of stall)
    at the speed it was computed at, and the line is reached."""
    m = _model("dcmotor")
    lim = motor_limits(m)
    rng = np.random.default_rng(0)
    datas = [mujoco.MjData(m) for _ in range(8)]
    over, on_line = 0.0, 0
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
                over = max(over, float(((torch.from_numpy(tau) - hi) / torch.from_numpy(lim.stall_torque)).max()),
                           float(((lo - torch.from_numpy(tau)) / torch.from_numpy(lim.stall_torque)).max()))
                on_line += int(lim.at_limit(torch.from_numpy(w), torch.from_numpy(tau)).sum())
    assert over <= 0.01, f"a joint delivered {over:.1%} of its stall torque beyond the line"
    assert on_line > 100, "the rollout should drive the motors onto their limits"


def test_env_defaults_to_dcmotor_and_reports_it():
    env = make_env("jump", "go2", num_envs=2)
    assert env.cfg.motor == "dcmotor" and env.motor_limits.motor == "dcmotor"
    info = env.deployment_info()["motor"]
    assert info["model"] == "dcmotor" and info["no_load_speed"][2] == pytest.approx(15.70)
    ideal = make_env("jump", "go2", num_envs=2, motor="ideal")
    assert ideal.deployment_info()["motor"]["no_load_speed"][2] is None
    with pytest.raises(ValueError, match="unknown motor"):
        make_env("jump", "go2", num_envs=2, motor="servo")
