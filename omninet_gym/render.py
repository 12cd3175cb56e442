"""Offscreen MuJoCo frames of one robot of a batched env (``render_mode="rgb_array"``, ``play.py --video``)."""

from __future__ import annotations

import os
from typing import Any

import mujoco
import numpy as np


class RenderError(RuntimeError):
    """Frames cannot be rendered here (no offscreen GL backend)."""


CAMERAS: tuple[str, ...] = ("side", "front", "track")
"""Camera choices: ``side`` (default) and ``front`` follow the base in x, y only, at a fixed height, so a jump is
seen rising against the grid and the height pole; ``track`` follows the base in 3-D (jumps look static)."""

LOOKAT_HEIGHT = 0.35
"""Height [m] the side and front cameras look at (about the standing base height)."""


def place_camera(cam: mujoco.MjvCamera, kind: str, base_pos: np.ndarray, base_body: int) -> None:
    """Point ``cam`` for ``kind`` at a robot whose base is at ``base_pos`` (world)."""
    if kind == "track":
        cam.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        cam.trackbodyid = base_body
        cam.distance, cam.elevation, cam.azimuth = 1.8, -15.0, 120.0
        return
    if kind not in CAMERAS:
        raise RenderError(f"unknown camera {kind!r}; valid: {list(CAMERAS)}")
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [float(base_pos[0]), float(base_pos[1]), LOOKAT_HEIGHT]
    cam.distance, cam.elevation = 2.4, -4.0
    cam.azimuth = 90.0 if kind == "side" else 180.0


class FrameRenderer:
    """RGB frames (height, width, 3) of one robot: its base and joint state copied into an ``MjData`` of the env's
    model and drawn offscreen. Needs an offscreen GL backend: ``MUJOCO_GL=egl`` or ``osmesa``, set before mujoco is
    first imported; without one the constructor raises :class:`RenderError` saying what to install."""

    def __init__(self, model: mujoco.MjModel, width: int = 640, height: int = 480, camera: str = "side") -> None:
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        gl = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as e:  # mujoco raises FatalError / RuntimeError depending on the GL backend
            raise RenderError(
                f"MuJoCo offscreen rendering is unavailable with MUJOCO_GL={gl}: {type(e).__name__}: {e}. It needs "
                "EGL (apt: libegl1 libegl-mesa0 libgl1-mesa-dri; MUJOCO_GL=egl) or OSMesa (apt: libosmesa6; "
                "MUJOCO_GL=osmesa)"
            ) from None
        self.model = model
        self.data = mujoco.MjData(model)
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = 1  # the robot's geoms are in group 3, hidden by default
        self.cam = mujoco.MjvCamera()
        self.camera = camera
        self.base_body = model.body("base").id
        place_camera(self.cam, camera, np.zeros(3), self.base_body)

    def render(self, state: Any, index: int = 0) -> np.ndarray:
        """The frame of robot ``index`` of ``state`` (an ``omninet_gym.mdp.robot_state.RobotState``)."""
        d = self.data
        d.qpos[:3] = state.base_pos[index].cpu().numpy()
        d.qpos[3:7] = state.base_quat[index].cpu().numpy()
        d.qpos[7:] = state.joint_pos[index].cpu().numpy()
        mujoco.mj_forward(self.model, d)
        place_camera(self.cam, self.camera, d.qpos[:3], self.base_body)
        self.renderer.update_scene(d, camera=self.cam, scene_option=self.opt)
        return self.renderer.render()

    def close(self) -> None:
        self.renderer.close()


__all__ = ["CAMERAS", "LOOKAT_HEIGHT", "FrameRenderer", "RenderError", "place_camera"]
