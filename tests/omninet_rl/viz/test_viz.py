"""The rerun recording: geoms become primitives, the blueprint builds, a controller run has every entity."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
import rerun as rr

from omninet_rl.deploy.controller import ControlLoop
from omninet_rl.viz import recording as viz
from tests.omninet_rl.play_helpers import HopAgent, rrd_entities, rrd_verify

PRIMITIVES = {
    mujoco.mjtGeom.mjGEOM_BOX: rr.Boxes3D,
    mujoco.mjtGeom.mjGEOM_SPHERE: rr.Ellipsoids3D,
    mujoco.mjtGeom.mjGEOM_CYLINDER: rr.Cylinders3D,
    mujoco.mjtGeom.mjGEOM_CAPSULE: rr.Capsules3D,
}


def test_every_robot_geom_becomes_a_primitive():
    xml = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/><body name="b"><freejoint/>
      <geom type="box" size=".1 .2 .3"/><geom type="sphere" size=".05" pos="0 0 1"/>
      <geom type="cylinder" size=".02 .1"/><geom type="capsule" size=".02 .1" pos="1 0 0" euler="0 90 0"/>
    </body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    assert viz.geom_archetype(m, 0) is None  # planes are drawn as the ground
    for g in range(1, m.ngeom):
        arch = viz.geom_archetype(m, g)
        assert isinstance(arch, PRIMITIVES[mujoco.mjtGeom(m.geom_type[g])])
    # capsules start at their origin in rerun: the geom (centred at x = 1, axis along x) starts at x = 0.9
    cap = viz.geom_archetype(m, 4)
    start = cap.translations.as_arrow_array().to_pylist()[0]
    assert start == pytest.approx([0.9, 0.0, 0.0], abs=1e-6)


def test_blueprint_builds():
    assert isinstance(viz.blueprint(), rr.blueprint.Blueprint)


@pytest.mark.parametrize("terrain", ["flat", "rough"])
def test_controller_run_records_every_entity(tmp_path, terrain):
    from omninet_gym import make_env
    from omninet_rl.evaluation import eval_env_cfg

    env = make_env("jump", "go2", num_envs=2, seed=3, cfg=eval_env_cfg("jump", "go2", terrain))
    rr.set_strict_mode(True)  # wrong enums or shapes raise instead of warning
    try:
        loop = ControlLoop(env, HopAgent(oracle=env), HopAgent())
        path = tmp_path / "run.rrd"
        log = viz.RerunLogger(env, "save", str(path), controller=True)
        for k in range(110):
            user = np.tile([0.3, 0.0, 0.0, 0.6 if k >= 5 else 0.32], (2, 1))
            d = loop.act(user)
            log.log_step(k, d, user, ["test warning"] if k == 3 else [])
            env.step(d.actions)
        log.close()
    finally:
        rr.set_strict_mode(False)
        env.close()
    assert loop.machine.switch_steps[0], "the hop should have been switched out of"
    res = rrd_verify(path)
    assert res.returncode == 0, res.stderr
    ents = rrd_entities(path)
    for i in (0, 1):
        for e in ("base", "base/trunk", "FL_thigh/FL_thigh", "RR_calf/RR_calf0", "FL_foot/FL_foot", "trails/feet",
                  "trails/base", "pillars"):
            assert f"/world/env{i}/{e}" in ents, e
    for e in ("/plots/height/real", "/plots/height/estimated", "/plots/height/command", "/plots/height/switch",
              "/plots/feet/real", "/plots/feet/estimated", "/plots/velocity/estimated", "/plots/angles/FL",
              "/plots/torques/RR", "/timeline/phase", "/timeline/controller", "/status", "/events"):
        assert e in ents, e
    assert ("/world/ground/env0" if terrain == "rough" else "/world/ground") in ents


def test_logger_rejects_bad_modes():
    class Env:
        pass

    with pytest.raises(ValueError, match="needs a file name"):
        viz.RerunLogger(Env(), "save", None)
    with pytest.raises(ValueError, match="unknown rerun mode"):
        viz.RerunLogger(Env(), "stream", None)


def test_video_cameras_keep_a_jump_visible():
    """The side and front cameras follow the base in x, y but look at a fixed height: a rising base moves in the
    frame (the old tracking camera moved with it, so a jump was invisible)."""
    import mujoco
    import numpy as np
    import pytest

    from omninet_gym.render import LOOKAT_HEIGHT, place_camera
    from omninet_rl.viz.video import VideoError

    cam = mujoco.MjvCamera()
    for kind in ("side", "front"):
        for z in (0.34, 0.70):
            place_camera(cam, kind, np.array([1.5, -0.2, z]), base_body=1)
            assert cam.type == mujoco.mjtCamera.mjCAMERA_FREE
            assert list(cam.lookat) == pytest.approx([1.5, -0.2, LOOKAT_HEIGHT])
    place_camera(cam, "track", np.zeros(3), base_body=1)
    assert cam.type == mujoco.mjtCamera.mjCAMERA_TRACKING and cam.trackbodyid == 1
    with pytest.raises(VideoError, match="unknown camera"):
        place_camera(cam, "drone", np.zeros(3), base_body=1)


def test_scenes_have_a_ground_grid_and_a_height_pole_that_never_collides():
    import mujoco
    from omninet_robots import GO2

    for terrain in ("flat", "rough"):
        m = mujoco.MjModel.from_xml_path(str(GO2.scene_path(terrain)))
        assert m.geom_matid[m.geom("floor").id] >= 0  # the grid material
        pole = m.geom("height_pole").id
        assert m.geom_contype[pole] == 0 and m.geom_conaffinity[pole] == 0
