"""What a viewer needs to draw the simulation, engine-neutral (no ROS, no engine): every
part as a primitive shape with its world pose, size and colour. Both engines describe
their robots so (Robot.shapes), the arena is ArenaConfig.boxes; the bridge turns shapes
into visualization_msgs/MarkerArray (Foxglove, RViz), render.py into video frames."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

KINDS = ("sphere", "box", "cylinder", "capsule")


@dataclass(frozen=True)
class Shape:
    """One primitive: kind (sphere | box | cylinder | capsule), centre and orientation in
    the world (quaternion w, x, y, z), size: full extents along its own x, y, z (a capsule:
    2 r, 2 r and the length of its cylinder, along its z), colour RGBA."""

    name: str
    kind: str
    position: tuple[float, float, float]
    quaternion: tuple[float, float, float, float]
    scale: tuple[float, float, float]
    rgba: tuple[float, float, float, float]


def yaw_quaternion(yaw: float) -> tuple[float, float, float, float]:
    return (math.cos(yaw / 2), 0.0, 0.0, math.sin(yaw / 2))


def quaternion_of(rot: np.ndarray) -> tuple[float, float, float, float]:
    """(w, x, y, z) of a 3 x 3 rotation matrix (Shepperd's method)."""
    r = np.asarray(rot, dtype=np.float64).reshape(3, 3)
    tr = r[0, 0] + r[1, 1] + r[2, 2]
    if tr > 0:
        s = 2.0 * math.sqrt(1.0 + tr)
        q = (0.25 * s, (r[2, 1] - r[1, 2]) / s, (r[0, 2] - r[2, 0]) / s, (r[1, 0] - r[0, 1]) / s)
    else:
        i = int(np.argmax(np.diag(r)))
        j, k = (i + 1) % 3, (i + 2) % 3
        s = 2.0 * math.sqrt(1.0 + r[i, i] - r[j, j] - r[k, k])
        v = [0.0, 0.0, 0.0]
        v[i] = 0.25 * s
        v[j] = (r[j, i] + r[i, j]) / s
        v[k] = (r[k, i] + r[i, k]) / s
        q = ((r[k, j] - r[j, k]) / s, *v)
    q = np.array(q)
    q /= np.linalg.norm(q)
    return tuple(float(v) for v in (q if q[0] >= 0 else -q))


def primitive(name: str, kind: str, position, rotation, size, rgba) -> Shape:
    """A Shape from a world pose (rotation: 3 x 3) and an engine-neutral size: sphere
    radius; box full extents; cylinder and capsule (radius, cylinder length)."""
    size = tuple(float(s) for s in np.atleast_1d(size))
    if kind == "sphere":
        scale = (2 * size[0],) * 3
    elif kind == "box":
        scale = size
    else:
        scale = (2 * size[0], 2 * size[0], size[1])
    return Shape(name, kind, tuple(float(v) for v in position), quaternion_of(rotation), scale,
                 tuple(float(v) for v in rgba))


def axes(position, rotation: np.ndarray, length: float = 0.6):
    """(start, end, rgba) of a body's three axes (red x, green y, blue z)."""
    colours = ((0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0))
    start = np.asarray(position, dtype=np.float64)
    return [(tuple(map(float, start)), tuple(map(float, start + length * rotation[:, i])),
             colours[i]) for i in range(3)]


def split_capsule(shape: Shape) -> list[Shape]:
    """A capsule as viewers without one draw it: a cylinder and two sphere caps."""
    if shape.kind != "capsule":
        return [shape]
    d, length = shape.scale[0], shape.scale[2]
    w, x, y, z = shape.quaternion
    axis = np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])
    out = [Shape(shape.name, "cylinder", shape.position, shape.quaternion, shape.scale,
                 shape.rgba)]
    for sign, end in ((1, "cap_a"), (-1, "cap_b")):
        c = tuple(float(v) for v in np.add(shape.position, sign * length / 2 * axis))
        out.append(Shape(f"{shape.name}_{end}", "sphere", c, shape.quaternion, (d, d, d),
                         shape.rgba))
    return out
