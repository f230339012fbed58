"""Offscreen rendering of a robot run: PNG frames and MP4/GIF videos, with a
camera that follows the robot (MuJoCo Renderer; headless, MUJOCO_GL=egl)."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from .robots import Robot  # noqa: E402


class FollowCamera:
    """Renders the scene from a camera that tracks the robot body."""

    def __init__(self, robot: Robot, width: int = 640, height: int = 480,
                 distance: float = 4.0, elevation: float = -30.0, azimuth: float = 135.0):
        self.robot = robot
        self.renderer = mujoco.Renderer(robot.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = robot.body_id
        self.camera.distance, self.camera.elevation = distance, elevation
        self.camera.azimuth = azimuth

    def frame(self) -> np.ndarray:
        """(height, width, 3) uint8 image of the current state."""
        self.renderer.update_scene(self.robot.data, camera=self.camera)
        return self.renderer.render().copy()

    def close(self) -> None:
        self.renderer.close()


def save_png(robot: Robot, path: str | os.PathLike, **camera) -> Path:
    cam = FollowCamera(robot, **camera)
    try:
        imageio.imwrite(path, cam.frame())
    finally:
        cam.close()
    return Path(path)


class VideoRecorder:
    """Collects frames every `every` control steps and writes MP4 or GIF
    (by the file suffix) on close."""

    def __init__(self, robot: Robot, path: str | os.PathLike, fps: int = 25, every: int = 4,
                 **camera):
        self.path, self.fps, self.every = Path(path), fps, max(1, int(every))
        self.cam = FollowCamera(robot, **camera)
        self.frames: list[np.ndarray] = []
        self._count = 0

    def capture(self) -> None:
        if self._count % self.every == 0:
            self.frames.append(self.cam.frame())
        self._count += 1

    def close(self) -> Path:
        self.cam.close()
        self.path.parent.mkdir(parents=True, exist_ok=True)
        if self.path.suffix == ".gif":
            imageio.mimsave(self.path, self.frames, duration=1.0 / self.fps, loop=0)
        else:
            imageio.mimsave(self.path, self.frames, fps=self.fps, macro_block_size=8)
        return self.path
