"""What a viewer needs to draw the simulation, from the MuJoCo model itself (no ROS):
every geom but the floor as a primitive shape with its world pose, size and colour,
split into the static arena (walls, obstacles: the world body's geoms) and the moving
robot; plus the robot's body axes. The bridge turns these into a
visualization_msgs/MarkerArray (Foxglove, RViz)."""

from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np

# MuJoCo geom type -> the shape a viewer draws (a capsule: a cylinder and two caps)
KINDS = {int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere", int(mujoco.mjtGeom.mjGEOM_BOX): "box",
         int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
         int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
         int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "sphere"}


@dataclass(frozen=True)
class Shape:
    """One primitive: kind (sphere | box | cylinder), centre and orientation in the world
    (quaternion w, x, y, z), full extent along its own x, y, z (m), colour RGBA."""

    name: str
    kind: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


def _rgba(model: mujoco.MjModel, g: int) -> tuple[float, ...]:
    mat = int(model.geom_matid[g])
    rgba = model.mat_rgba[mat] if mat >= 0 else model.geom_rgba[g]
    return tuple(float(v) for v in rgba)


def shapes(model: mujoco.MjModel, data: mujoco.MjData, static: bool) -> list[Shape]:
    """The arena's geoms (static=True: those of the world body, the floor left out) or
    the robot's (static=False), where they are now."""
    out = []
    quat = np.zeros(4)
    for g in range(model.ngeom):
        kind = KINDS.get(int(model.geom_type[g]))
        if kind is None or (int(model.geom_bodyid[g]) == 0) != static:
            continue  # planes and meshes are not drawn; the other half of the scene
        mujoco.mju_mat2Quat(quat, data.geom_xmat[g])
        size = model.geom_size[g]
        name = model.geom(g).name or f"geom{g}"
        pos, q, rgba = tuple(map(float, data.geom_xpos[g])), tuple(map(float, quat)), \
            _rgba(model, g)
        if kind == "sphere":
            out.append(Shape(name, "sphere", pos, q, (2 * size[0],) * 3, rgba))
        elif kind == "box":
            out.append(Shape(name, "box", pos, q, tuple(2 * float(s) for s in size), rgba))
        else:  # cylinder, capsule: radius size[0], half length size[1], along local z
            r, half = float(size[0]), float(size[1])
            out.append(Shape(name, "cylinder", pos, q, (2 * r, 2 * r, 2 * half), rgba))
            if kind == "capsule":
                axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
                for sign, end in ((1, "cap_a"), (-1, "cap_b")):
                    c = tuple(float(v) for v in data.geom_xpos[g] + sign * half * axis)
                    out.append(Shape(f"{name}_{end}", "sphere", c, q, (2 * r,) * 3, rgba))
    return out


def body_axes(model: mujoco.MjModel, data: mujoco.MjData, length: float = 0.6
              ) -> list[tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]]:
    """(start, end, rgba) of the robot body's three axes (red x, green y, blue z)."""
    body = model.body("robot").id
    start = data.xpos[body]
    rot = data.xmat[body].reshape(3, 3)
    colours = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0))
    return [(tuple(map(float, start)), tuple(map(float, start + length * rot[:, i])), colours[i])
            for i in range(3)]
