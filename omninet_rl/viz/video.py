"""Offscreen MuJoCo video of one env (``play.py --video``): the ``.mp4`` / ``.gif`` writer."""

from __future__ import annotations

from pathlib import Path
from typing import Any

from PIL import Image

from omninet_gym.render import FrameRenderer, RenderError

VideoError = RenderError
"""Video cannot be written here (no offscreen GL, or no encoder installed)."""


class VideoRecorder:
    """Offscreen MuJoCo frames of one env (``camera``: see ``omninet_gym.render.CAMERAS``) to ``.mp4`` (imageio +
    imageio-ffmpeg, the ``video`` extra) or ``.gif`` (Pillow). ``MUJOCO_GL`` (``egl`` or ``osmesa``) must be set before
    mujoco is first imported; ``play.py --video`` does that. Software GL renders about 10 frames/s at 640x480 on two CPU
    cores."""

    def __init__(self, env: Any, path: str, width: int = 640, height: int = 480, env_index: int = 0,
                 fps: float | None = None, camera: str = "side"):
        self.path = Path(path)
        suffix = self.path.suffix.lower()
        if suffix not in (".mp4", ".gif"):
            raise VideoError(f"--video writes .mp4 or .gif, got {self.path.name}")
        self.fps = fps or 1.0 / env.step_dt
        self._writer: Any = None
        self._gif: list[Any] = []
        if suffix == ".mp4":
            try:
                import imageio.v2 as iio  # pyright: ignore[reportMissingImports]  (the video extra)
                import imageio_ffmpeg  # noqa: F401  # pyright: ignore[reportMissingImports]  (the ffmpeg binary imageio uses)
            except ImportError as e:
                raise VideoError(f"mp4 needs imageio and imageio-ffmpeg (pip install imageio imageio-ffmpeg, or "
                                 f"the omninet 'video' extra); or write a .gif instead ({e})") from None
            self._iio = iio
        self.env = env
        self.env_index = env_index
        self.frame_renderer = FrameRenderer(env.model, width, height, camera)
        self.frames = 0

    def add(self) -> None:
        """Render the env's current state."""
        frame = self.frame_renderer.render(self.env.state, self.env_index)
        if self.path.suffix.lower() == ".mp4":
            if self._writer is None:
                self.path.parent.mkdir(parents=True, exist_ok=True)
                self._writer = self._iio.get_writer(str(self.path), fps=self.fps, codec="libx264", quality=7,
                                                    macro_block_size=8)
            self._writer.append_data(frame)
        else:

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
        self.frame_renderer.close()
        return self.path
