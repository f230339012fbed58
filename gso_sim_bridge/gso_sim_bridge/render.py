"""Offscreen rendering of a robot run: PNG frames and MP4/GIF videos, with a camera that
follows the robot (MuJoCo's renderer, headless with MUJOCO_GL=egl). The picture is made
from the engine-neutral scene (Robot.shapes): the same for a MuJoCo and an ODE robot."""

from __future__ import annotations

import os
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")

import imageio.v2 as imageio  # noqa: E402
import mujoco  # noqa: E402
import numpy as np  # noqa: E402

from .robots import Robot  # noqa: E402

_TYPES = {"sphere": "sphere", "box": "box", "cylinder": "cylinder", "capsule": "capsule"}


def _size(shape) -> str:
    """MJCF size attribute of a scene shape (half extents, radius and half length)."""
    sx, sy, sz = shape.scale
    if shape.kind == "sphere":
        return f"{sx / 2:g}"
    if shape.kind == "box":
        return f"{sx / 2:g} {sy / 2:g} {sz / 2:g}"
    return f"{sx / 2:g} {sz / 2:g}"


def _geom(shape, **where) -> str:
    attrs = " ".join(f'{k}="{" ".join(f"{v:g}" for v in vals)}"' for k, vals in where.items())
    rgba = " ".join(f"{c:g}" for c in shape.rgba)
    return (f'<geom type="{_TYPES[shape.kind]}" size="{_size(shape)}" rgba="{rgba}" '
            f'contype="0" conaffinity="0" {attrs}/>')


def display_model(robot: Robot) -> tuple[mujoco.MjModel, int]:
    """A model for the eye only: the floor, the arena's boxes and one mocap body per moving
    part of the robot (posed from robot.shapes(False) before each frame); and the index of
    the mocap body the camera follows (the robot's first part)."""
    static = "\n".join(_geom(s, pos=s.position, quat=s.quaternion) for s in robot.shapes(True))
    moving = "\n".join(f'<body name="part{i}" mocap="true">{_geom(s)}</body>'
                       for i, s in enumerate(robot.shapes(False)))
    xml = f"""<mujoco><visual><global offwidth="1280" offheight="720"/>
      <quality shadowsize="2048"/></visual>
      <asset><texture name="grid" type="2d" builtin="checker" rgb1=".82 .84 .86"
        rgb2=".68 .70 .72" width="512" height="512"/>
        <material name="grid" texture="grid" texrepeat="1 1" texuniform="true"/></asset>
      <worldbody><light pos="0 0 8" dir="0 0 -1" directional="true"/>
        <geom type="plane" size="0 0 0.1" material="grid"/>{static}{moving}</worldbody>
    </mujoco>"""
    model = mujoco.MjModel.from_xml_string(xml)
    return model, int(model.body("part0").id)


class FollowCamera:
    """Renders the scene from a camera that tracks the robot body."""

    def __init__(self, robot: Robot, width: int = 640, height: int = 480,
                 distance: float = 4.0, elevation: float = -30.0, azimuth: float = 135.0):
        self.robot = robot
        self.model, follow = display_model(robot)
        self.data = mujoco.MjData(self.model)
        self.renderer = mujoco.Renderer(self.model, height=height, width=width)
        self.camera = mujoco.MjvCamera()
        self.camera.type = mujoco.mjtCamera.mjCAMERA_TRACKING
        self.camera.trackbodyid = follow
        self.camera.distance, self.camera.elevation = distance, elevation
        self.camera.azimuth = azimuth

    def frame(self) -> np.ndarray:
        """(height, width, 3) uint8 image of the current state."""
        for i, s in enumerate(self.robot.shapes(False)):
            self.data.mocap_pos[i] = s.position
            self.data.mocap_quat[i] = s.quaternion
        mujoco.mj_forward(self.model, self.data)
        self.renderer.update_scene(self.data, camera=self.camera)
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
