"""Offscreen MuJoCo video of one env (``play.py --video``): the ``.mp4`` / ``.gif`` writer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import mujoco
import numpy as np


class VideoError(RuntimeError):
    """Video cannot be written here (no offscreen GL, or no encoder installed)."""


CAMERAS: tuple[str, ...] = ("side", "front", "track")
"""``--camera`` choices: ``side`` (default) and ``front`` follow the base in x, y only, at a fixed height, so a jump
is seen rising against the grid and the height pole; ``track`` follows the base in 3-D (jumps look static)."""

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
        raise VideoError(f"unknown camera {kind!r}; valid: {list(CAMERAS)}")
    cam.type = mujoco.mjtCamera.mjCAMERA_FREE
    cam.lookat[:] = [float(base_pos[0]), float(base_pos[1]), LOOKAT_HEIGHT]
    cam.distance, cam.elevation = 2.4, -4.0
    cam.azimuth = 90.0 if kind == "side" else 180.0


class VideoRecorder:
    """Offscreen MuJoCo frames of one env (``camera``: see :data:`CAMERAS`) to ``.mp4`` (imageio + imageio-ffmpeg, the ``video``
    extra) or ``.gif`` (Pillow). ``MUJOCO_GL`` (``egl`` or ``osmesa``) must be set before mujoco is first imported;
    ``play.py --video`` does that. Software GL renders about 10 frames/s at 640x480 on two CPU cores."""

    def __init__(self, env: Any, path: str, width: int = 640, height: int = 480, env_index: int = 0,
                 fps: float | None = None, camera: str = "side"):
        import os

        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in (".mp4", ".gif"):
            raise VideoError(f"--video writes .mp4 or .gif, got {self.path.name}")
        self.fps = fps or 1.0 / env.step_dt
        self._writer: Any = None
        self._gif: list[Any] = []
        if suffix == ".mp4":
            try:
                import imageio.v2 as iio
                import imageio_ffmpeg  # noqa: F401  (the ffmpeg binary imageio uses)
            except ImportError as e:
                raise VideoError(f"mp4 needs imageio and imageio-ffmpeg (pip install imageio imageio-ffmpeg, or "
                                 f"the omninet 'video' extra); or write a .gif instead ({e})") from None
            self._iio = iio
        else:
            try:
                import PIL.Image  # noqa: F401
            except ImportError:
                raise VideoError("gif needs Pillow (pip install pillow)") from None
        self.env = env
        self.env_index = env_index
        model = env.model
        model.vis.global_.offwidth = max(int(model.vis.global_.offwidth), width)
        model.vis.global_.offheight = max(int(model.vis.global_.offheight), height)
        gl = os.environ.get("MUJOCO_GL", "(unset: glfw, needs a display)")
        try:
            self.renderer = mujoco.Renderer(model, height=height, width=width)
        except Exception as e:  # mujoco raises FatalError / RuntimeError depending on the GL backend
            raise VideoError(
                f"MuJoCo offscreen rendering is unavailable with MUJOCO_GL={gl}: {type(e).__name__}: {e}. It needs "
                "EGL (apt: libegl1 libegl-mesa0 libgl1-mesa-dri; MUJOCO_GL=egl) or OSMesa (apt: libosmesa6; "
                "MUJOCO_GL=osmesa)"
            ) from None
        self.data = mujoco.MjData(model)
        self.opt = mujoco.MjvOption()
        self.opt.geomgroup[:] = 1  # the robot's geoms are in group 3, hidden by default
        self.cam = mujoco.MjvCamera()
        self.camera = camera
        self.base_body = model.body("base").id
        place_camera(self.cam, camera, np.zeros(3), self.base_body)
        self.frames = 0

    def add(self) -> None:
        """Render the env's current state."""
        s, i, d = self.env.state, self.env_index, self.data
        d.qpos[:3] = s.base_pos[i].cpu().numpy()
        d.qpos[3:7] = s.base_quat[i].cpu().numpy()
        d.qpos[7:] = s.joint_pos[i].cpu().numpy()
        mujoco.mj_forward(self.env.model, d)
        place_camera(self.cam, self.camera, d.qpos[:3], self.base_body)
        self.renderer.update_scene(d, camera=self.cam, scene_option=self.opt)
        frame = self.renderer.render()
        if self.path.suffix.lower() == ".mp4":
            if self._writer is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._writer = self._iio.get_writer(str(self.path), fps=self.fps, codec="libx264", quality=7,
                                                    macro_block_size=8)
            self._writer.append_data(frame)
        else:
            from PIL import Image

            if self.frames % 2 == 0:  # 25 fps gif
                self._gif.append(Image.fromarray(frame).resize((frame.shape[1] // 2, frame.shape[0] // 2)))
        self.frames += 1

    def close(self) -> Path:
        """Finish the file; returns its path."""
        if self._writer is not None:
            self._writer.close()
        elif self._gif:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            self._gif[0].save(self.path, save_all=True, append_images=self._gif[1:], duration=int(2000 / self.fps),
                              loop=0)
        self.renderer.close()
        return self.path
