"""The MJCF models against the published parameter tables (docs/notes/sources.md §S9)."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from omninet_robots import FOOT_NAMES, JOINT_NAMES, ROBOTS, get_robot

from omninet_gym.sim.motors import motor_limits

# joint limits and torque limits from Unitree's URDFs (Go2 release used by the authors; Aliengo aliengo_old)
TABLES = {
    "go2": {
        "mass": 15.019,
        "hip": (-1.0472, 1.0472),
        "front_thigh": (-1.5708, 3.4907),
        "rear_thigh": (-0.5236, 4.5379),
        "calf": (-2.7227, -0.83776),
        "effort": (23.7, 23.7, 45.43),
        "velocity": (30.1, 30.1, 15.70),
        # base height at the default pose with a level base, lowest feet touching (docs/notes/sources.md §S9)
        "standing_height": 0.33898,
    },
    "aliengo": {
        "mass": 20.638,
        "hip": (-1.221730476, 1.221730476),
        "front_thigh": (-1.047197551, 4.188790205),
        "rear_thigh": (-1.047197551, 4.188790205),
        "calf": (-2.775073511, -0.6457718232),
        "effort": (35.278, 35.278, 44.4),
        "velocity": (20.0, 20.0, 16.0),
        "standing_height": 0.33177,
    },
}


def _model(name: str, terrain: str = "flat", motor: str = "dcmotor") -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_path(str(get_robot(name).scene_path(terrain, motor)))


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_mass_and_order(name):
    m = _model(name)
    t = TABLES[name]
    assert m.body_subtreemass[m.body("base").id] == pytest.approx(t["mass"], abs=1e-6)
    assert get_robot(name).total_mass == pytest.approx(t["mass"])
    assert tuple(m.joint(i).name for i in range(1, m.njnt)) == JOINT_NAMES
    assert tuple(m.joint(int(m.actuator_trnid[i, 0])).name for i in range(m.nu)) == JOINT_NAMES


@pytest.mark.parametrize(("name", "motor"), [(n, m) for n in sorted(ROBOTS) for m in get_robot(n).motors])
def test_joint_limits_and_actuators(name, motor):
    m, t, spec = _model(name, motor=motor), TABLES[name], get_robot(name)
    limits = motor_limits(m)
    assert limits.motor == motor
    for j, jn in enumerate(JOINT_NAMES):
        part = jn.split("_")[1]
        key = part if part != "thigh" else ("front_thigh" if jn[0] == "F" else "rear_thigh")
        np.testing.assert_allclose(m.jnt_range[j + 1], t[key], atol=1e-9)
        np.testing.assert_allclose(m.actuator_ctrlrange[j], t[key], atol=1e-9)
        effort = t["effort"][("hip", "thigh", "calf").index(part)]
        if motor == "unitree":  # the vendor curve's peak (docs/notes/design.md): below the URDF effort
            effort = limits.peak_torque[j]
            assert effort < t["effort"][("hip", "thigh", "calf").index(part)]
        np.testing.assert_allclose(m.actuator_forcerange[j], (-effort, effort), atol=1e-9)
        if motor == "ideal":
            assert m.actuator_gainprm[j, 0] == spec.kp and m.actuator_biasprm[j, 1] == -spec.kp
            assert m.actuator_biasprm[j, 2] == -spec.kd
            assert limits.no_load_speed[j] == np.inf and m.dof_armature[6 + j] == 0
        else:  # <dcmotor>: kp, kd in its controller; no-load speed = the URDF velocity limit (dcmotor)
            assert m.actuator_gainprm[j, 4] == spec.kp and m.actuator_gainprm[j, 6] == spec.kd
            assert m.dof_armature[6 + j] == pytest.approx(m.dof_armature[6 + j % 3])
            if motor == "dcmotor":
                assert limits.no_load_speed[j] == pytest.approx(t["velocity"][("hip", "thigh", "calf").index(part)])
    # the default pose is inside the limits
    q0 = np.array(spec.default_joint_pos)
    assert np.all(q0 >= m.jnt_range[1:, 0]) and np.all(q0 <= m.jnt_range[1:, 1])


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_standing_height_at_default_pose(name):
    """Level base at the default pose, lowest foot sphere touching z=0: the table's base height."""
    m, spec = _model(name), get_robot(name)
    d = mujoco.MjData(m)
    d.qpos[:7] = [0, 0, 0, 1, 0, 0, 0]
    d.qpos[7:] = spec.default_joint_pos
    mujoco.mj_kinematics(m, d)
    lowest = min(d.geom_xpos[m.geom(f).id][2] - m.geom_size[m.geom(f).id][0] for f in FOOT_NAMES)
    assert -lowest == pytest.approx(TABLES[name]["standing_height"], abs=2e-4)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_contacts_ground_only(name):
    """Feet, trunk (with head), hips, thighs and calves collide with the floor; robot geoms never with each other."""
    m = _model(name)
    floor = m.geom("floor").id
    robot = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0]
    bodies = {m.body(int(m.geom_bodyid[g])).name for g in robot}
    expected = {"base"} | {f"{leg}_{p}" for leg in ("FL", "FR", "RL", "RR") for p in ("hip", "thigh", "calf", "foot")}
    assert bodies == expected
    for g in robot:
        assert (m.geom_contype[g] & m.geom_conaffinity[floor]) or (m.geom_contype[floor] & m.geom_conaffinity[g])
        for h in robot:
            assert not (m.geom_contype[g] & m.geom_conaffinity[h]) and not (m.geom_contype[h] & m.geom_conaffinity[g])


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_sites_and_rough_scene(name):
    m = _model(name)
    for f in FOOT_NAMES:
        assert m.site(f).bodyid[0] == m.body(f).id
    assert m.site("imu").bodyid[0] == m.body("base").id
    rough = _model(name, "rough")
    assert rough.nhfield == 1 and rough.geom("floor").type[0] == mujoco.mjtGeom.mjGEOM_HFIELD


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_holds_default_pose_standing(name):
    """With zero action the kp-40 PD holds the robot up (sag only; docs/notes/sources.md §S9)."""
    m, spec = _model(name), get_robot(name)
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    for _ in range(600):
        mujoco.mj_step(m, d)
    assert 0.22 < d.qpos[2] < spec.spawn_height
    assert d.ncon == 4


def test_unknown_robot():
    with pytest.raises(ValueError, match="valid robots"):
        get_robot("spot")
