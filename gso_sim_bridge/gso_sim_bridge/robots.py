"""MuJoCo robots shaped like simulation environments (no ROS import).

    robot = make_robot("spherical", arena="none", seed=1)
    x = robot.reset(seed=1)        # (n,) sensors
    x = robot.step(y)              # y: (m,) motors in [-1, 1]; one control period
    robot.ground_truth()           # position, orientation, velocities (world and body)
    robot.odometry()               # orientation and body-frame twist as plain floats

Robots: SPHERICAL (ball with three internal masses; motors = mass target
positions, sensors = world z-component of each body axis) and TwoWheeled
(differential drive; motors = desired wheel speeds, sensors = measured wheel
speeds). Models live in `models/*.xml`; the arena (walls, obstacles) is added
to the model's world at the `<!-- ARENA -->` marker.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from pathlib import Path
from typing import NamedTuple

import mujoco
import numba
import numpy as np

MODEL_DIR = Path(__file__).resolve().parent / "models"
ARENA_MARKER = "<!-- ARENA -->"
ARENAS = ("none", "walls", "cluttered")


ARENA_SIZE_RANGE = (2.5, 100.0)  # m, half side length


@dataclass(frozen=True)
class ArenaConfig:
    """Square arena of side 2*half_size, closed by walls; `cluttered` adds
    `obstacles` boxes placed by `layout_seed` (same seed, same arena), none
    within `clearance` of the start position."""

    kind: str = "none"
    half_size: float = 5.0  # m; the TwoWheeled robot (1.1 m wide) needs ~9 lengths to cross
    obstacles: int = 12
    layout_seed: int = 0
    clearance: float = 1.5  # m around the start
    wall_height: float = 0.5

    def __post_init__(self):
        if self.kind not in ARENAS:
            raise ValueError(f"arena must be one of {ARENAS}, got {self.kind!r}")
        low, high = ARENA_SIZE_RANGE
        if not (math.isfinite(self.half_size) and low <= self.half_size <= high):
            raise ValueError(f"arena half_size must be in [{low}, {high}] m, got "
                             f"{self.half_size}")
        if self.obstacles < 0:
            raise ValueError(f"obstacles must be >= 0, got {self.obstacles}")

    def geoms_xml(self) -> str:
        if self.kind == "none":
            return ""
        s, t, hgt = self.half_size, 0.1, self.wall_height
        common = 'contype="2" conaffinity="2" material="wall"'
        out = [
            f'<geom name="wall_n" type="box" pos="0 {s + t} {hgt / 2}" size="{s + 2 * t} {t} {hgt / 2}" {common}/>',  # noqa: E501
            f'<geom name="wall_s" type="box" pos="0 {-s - t} {hgt / 2}" size="{s + 2 * t} {t} {hgt / 2}" {common}/>',  # noqa: E501
            f'<geom name="wall_e" type="box" pos="{s + t} 0 {hgt / 2}" size="{t} {s} {hgt / 2}" {common}/>',  # noqa: E501
            f'<geom name="wall_w" type="box" pos="{-s - t} 0 {hgt / 2}" size="{t} {s} {hgt / 2}" {common}/>',  # noqa: E501
        ]
        if self.kind == "cluttered":
            for i, (x, y, sx, sy, yaw) in enumerate(self.obstacle_layout()):
                out.append(
                    f'<geom name="obstacle{i}" type="box" pos="{x:.4f} {y:.4f} {hgt / 2}" '
                    f'size="{sx:.4f} {sy:.4f} {hgt / 2}" euler="0 0 {yaw:.4f}" '
                    f'contype="2" conaffinity="2" material="obstacle"/>')
        return "\n    ".join(out)

    def obstacle_layout(self) -> list[tuple[float, float, float, float, float]]:
        """(x, y, half-size x, half-size y, yaw) per obstacle, from layout_seed."""
        rng = np.random.default_rng(self.layout_seed)
        for _attempt in range(30):  # greedy draws can get stuck: start over, same generator
            placed: list[tuple[float, float, float, float, float]] = []
            for _try in range(200 + 50 * self.obstacles):
                if len(placed) == self.obstacles:
                    return placed
                sx, sy = rng.uniform(0.2, 0.6, 2)
                x, y = rng.uniform(-self.half_size + 0.8, self.half_size - 0.8, 2)
                r = math.hypot(sx, sy)
                if math.hypot(x, y) < self.clearance + r:
                    continue
                # gaps of at least a robot width, so no region is sealed off
                if any(math.hypot(x - px, y - py) < r + math.hypot(psx, psy) + 1.2
                       for px, py, psx, psy, _ in placed):
                    continue
                placed.append((float(x), float(y), float(sx), float(sy),
                               float(rng.uniform(0, np.pi))))
            if len(placed) == self.obstacles:
                return placed
        raise ValueError(f"cannot place {self.obstacles} obstacles with robot-wide gaps in a "
                         f"{2 * self.half_size:g} m arena")


class ColouredNoise:
    """LpzRobots' coloured uniform sensor noise, per channel:
    n <- n + sqrt(tau) * U(-1, 1) * sigma - tau * n; the sensor reads x + n."""

    def __init__(self, size: int, sigma: float, tau: float = 0.1, seed: int = 0):
        if not (math.isfinite(sigma) and sigma >= 0):
            raise ValueError(f"sensor_noise must be >= 0, got {sigma}")
        if not (0 < tau <= 1):
            raise ValueError(f"noise tau must be in (0, 1], got {tau}")
        self.size, self.sigma, self.tau = size, float(sigma), float(tau)
        self.reset(seed)

    BLOCK = 1024  # steps of U(-1, 1) drawn at once: the same numbers as one draw per step

    def reset(self, seed: int) -> None:
        self.rng = np.random.default_rng(seed)
        self.state = np.zeros(self.size)
        self._kick = np.empty((0, self.size))
        self._next = 0

    def sample(self) -> np.ndarray:
        if self.sigma == 0.0:
            return self.state
        if self._next == len(self._kick):  # (the generator fills a block in draw order)
            u = self.rng.uniform(-1.0, 1.0, (self.BLOCK, self.size))
            self._kick, self._next = math.sqrt(self.tau) * u * self.sigma, 0
        self.state += self._kick[self._next] - self.tau * self.state
        self._next += 1
        return self.state


@dataclass
class GroundTruth:
    """Body state for measurement (SI units; quaternion w, x, y, z)."""

    time: float
    position: np.ndarray  # (3,) world, m
    quaternion: np.ndarray  # (4,) body -> world
    rotation: np.ndarray  # (3, 3) body -> world; column i = body axis i in world
    linear_velocity: np.ndarray  # (3,) world, m/s
    angular_velocity: np.ndarray  # (3,) world, rad/s
    linear_velocity_body: np.ndarray  # (3,) body frame
    angular_velocity_body: np.ndarray  # (3,) body frame


class BodyViews(NamedTuple):
    """The robot body's state in MuJoCo's own arrays (views, float64, contiguous: checked
    when the robot is built): position (3, world), orientation quaternion w, x, y, z (4),
    rotation matrix body -> world row by row (9), free joint velocity (6: linear in the
    world frame, angular in the body frame)."""
    xpos: np.ndarray
    xquat: np.ndarray
    xmat: np.ndarray
    qvel: np.ndarray


@numba.njit(cache=True)
def _odometry_into(out, xquat, xmat, qvel):
    """out = quaternion (4), R^T v_world (3, the body-frame linear velocity), the free
    joint's angular velocity (3, body frame), in this order of operations."""
    for i in range(4):
        out[i] = xquat[i]
    vx, vy, vz = qvel[0], qvel[1], qvel[2]
    out[4] = xmat[0] * vx + xmat[3] * vy + xmat[6] * vz
    out[5] = xmat[1] * vx + xmat[4] * vy + xmat[7] * vz
    out[6] = xmat[2] * vx + xmat[5] * vy + xmat[8] * vz
    for i in range(3):
        out[7 + i] = qvel[3 + i]


@functools.cache
def _odometry_entry():
    """_odometry_into without numba's type dispatch (its arguments are checked once, in
    Robot.__init__: the body views and a 10-vector)."""
    vec = numba.float64[::1]
    return _odometry_into.compile((vec, vec, vec, vec))


class Robot:
    """A MuJoCo robot stepped one control period at a time."""

    kind = ""
    model_file = ""
    # the behaviour measures that make sense for this robot (gso_experiments.metrics):
    # "rolling_axis" = share of time per body axis of rotation (a rolling robot);
    # "coverage" = the coverage count at several cell sizes and windows (a driving robot)
    measures: tuple[str, ...] = ()
    sensor_names: tuple[str, ...] = ()
    motor_names: tuple[str, ...] = ()

    def __init__(self, arena: str | ArenaConfig = "none", seed: int = 0,
                 control_period: float = 0.01, physics_substeps: int | None = None,
                 sensor_noise: float = 0.05):
        self.arena = arena if isinstance(arena, ArenaConfig) else ArenaConfig(kind=arena)
        xml = (MODEL_DIR / self.model_file).read_text()
        self.model = mujoco.MjModel.from_xml_string(
            xml.replace(ARENA_MARKER, self.arena.geoms_xml()))
        if not (math.isfinite(control_period) and control_period > 0):
            raise ValueError(f"control_period must be > 0, got {control_period}")
        if physics_substeps is None:
            physics_substeps = max(1, round(control_period / self.model.opt.timestep))
        if int(physics_substeps) < 1:
            raise ValueError(f"physics_substeps must be >= 1, got {physics_substeps}")
        self.control_period = float(control_period)
        self.substeps = int(physics_substeps)
        # physics step follows from the control period: substeps * timestep == period
        self.model.opt.timestep = self.control_period / self.substeps
        self.data = mujoco.MjData(self.model)
        self.body_id = self.model.body("robot").id
        # views into MuJoCo's arrays (they live as long as self.data), read at every step
        # by compiled code called without numba's type dispatch: checked here, once
        d, b = self.data, self.body_id
        self.body_views = BodyViews(d.xpos[b], d.xquat[b], d.xmat[b], d.qvel[0:6])
        for a, size in zip(self.body_views, (3, 4, 9, 6), strict=True):
            if not (a.dtype == np.float64 and a.shape == (size,) and a.flags.c_contiguous):
                raise ValueError("MuJoCo's body state is not a contiguous float64 vector")
        self._odometry_out = np.empty(10)
        self.m = len(self.motor_names)
        self.n = len(self.sensor_names)
        self.noise = ColouredNoise(self.n, sensor_noise, seed=seed)
        self.seed = int(seed)
        self.steps = 0
        self.reset(seed)

    # -------------------------------------------------------------- interface
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Back to the start pose at rest; reseeds the sensor noise."""
        if seed is not None:
            self.seed = int(seed)
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self.noise.reset(self.seed)
        self.steps = 0
        self._motors = np.zeros(self.m)
        return self.sensors()

    def step(self, y) -> np.ndarray:
        """Apply motors y (m,), clipped to [-1, 1], for one control period."""
        ya = y if type(y) is np.ndarray and y.dtype == np.float64 else \
            np.asarray(y, dtype=np.float64)
        if ya.shape != (self.m,):
            raise ValueError(f"motor vector must have shape ({self.m},), got {ya.shape}")
        # a sum is finite if every element is (cheap); only then is the full check needed
        if not math.isfinite(ya.sum()) and not np.all(np.isfinite(ya)):
            raise ValueError(f"motor vector must be finite, got {ya.tolist()}")
        self._motors = np.minimum(np.maximum(ya, -1.0), 1.0)  # = np.clip, without its wrapper
        np.multiply(self._motors, self.ctrl_scale, out=self.data.ctrl)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self.steps += 1
        return self.sensors()

    def sensors(self) -> np.ndarray:
        """Current sensor values (n,) with noise (advances the noise process)."""
        return self.clean_sensors() + self.noise.sample()

    @property
    def time(self) -> float:
        return float(self.data.time)

    @property
    def motors(self) -> np.ndarray:
        """The (clipped) motor values last applied."""
        return self._motors.copy()

    def ground_truth(self) -> GroundTruth:
        xpos, xquat, xmat, qvel = self.body_views
        rot = xmat.reshape(3, 3).copy()
        lin_w = qvel[:3].copy()
        ang_b = qvel[3:6].copy()
        return GroundTruth(time=float(self.data.time), position=xpos.copy(),
                           quaternion=xquat.copy(), rotation=rot,
                           linear_velocity=lin_w, angular_velocity=rot @ ang_b,
                           linear_velocity_body=np.array(self.odometry()[1]),
                           angular_velocity_body=ang_b)

    def odometry(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """(quaternion w, x, y, z; linear velocity in the body frame; angular velocity in
        the body frame), plain floats: what the bridge publishes as nav_msgs/Odometry and
        what the in-process runner gives a teacher - one computation for both, so the two
        agree bit for bit. (Compiled: it runs at every step of a reward run, where three
        tolist() calls and the float arithmetic in Python cost 1.7 us, this 1.1 us.)"""
        out, (_, xquat, xmat, qvel) = self._odometry_out, self.body_views
        _odometry_entry()(out, xquat, xmat, qvel)
        o = out.tolist()
        return tuple(o[0:4]), tuple(o[4:7]), tuple(o[7:10])

    # ------------------------------------------------------------ per robot
    ctrl_scale = 1.0

    def clean_sensors(self) -> np.ndarray:
        raise NotImplementedError


class Spherical(Robot):
    """Ball with three internal masses. Motor i: target position of mass i,
    y_i * 0.2 m. Sensor i: world z-component of body axis i, in [-1, 1]."""

    kind = "spherical"
    model_file = "spherical.xml"
    measures = ("rolling_axis",)
    sensor_names = ("axis1_z", "axis2_z", "axis3_z")
    motor_names = ("mass1", "mass2", "mass3")
    ctrl_scale = 0.2  # slider range: 0.2 * diameter (1 m)

    def clean_sensors(self) -> np.ndarray:
        return self.data.xmat[self.body_id].reshape(3, 3)[2, :].copy()

    def sensors(self) -> np.ndarray:
        # = clean_sensors() + noise, without the copy (the sum is a new array)
        return self.data.xmat[self.body_id, 6:9] + self.noise.sample()


class TwoWheeled(Robot):
    """Differential drive. Motor i: desired wheel angular velocity y_i * 12 rad/s.
    Sensor i: measured wheel angular velocity / 12 rad/s."""

    kind = "twowheeled"
    model_file = "twowheeled.xml"
    measures = ("coverage",)
    sensor_names = ("wheel_left_speed", "wheel_right_speed")
    motor_names = ("wheel_left", "wheel_right")
    ctrl_scale = 12.0  # rad/s at |y| = 1
    max_speed = 12.0

    def __init__(self, *args, **kwargs):
        self._wheel_dofs = None
        super().__init__(*args, **kwargs)

    def clean_sensors(self) -> np.ndarray:
        if self._wheel_dofs is None:
            self._wheel_dofs = np.array([self.model.joint(j).dofadr[0]
                                         for j in ("wheel_left", "wheel_right")])
        return self.data.qvel[self._wheel_dofs] / self.max_speed


ROBOTS = {"spherical": Spherical, "twowheeled": TwoWheeled}


def make_robot(kind: str, **kwargs) -> Robot:
    """Robot by name ('spherical' | 'twowheeled'); kwargs go to Robot()."""
    try:
        cls = ROBOTS[kind]
    except KeyError:
        raise ValueError(f"robot must be one of {sorted(ROBOTS)}, got {kind!r}") from None
    return cls(**kwargs)


# The defaults of the bridge's parameters, defined once here (the sim_bridge node's
# parameter table takes its defaults from this dict, the in-process runner fills
# missing keys from it).
BRIDGE_DEFAULTS = {
    "robot": "spherical", "arena": ArenaConfig.kind, "arena_size": ArenaConfig.half_size,
    "obstacles": ArenaConfig.obstacles, "arena_seed": ArenaConfig.layout_seed, "seed": 0,
    "control_period": 0.01, "physics_substeps": 4, "sensor_noise": 0.05,
}


def robot_from_params(cfg: dict, seed: int | None = None) -> Robot:
    """The robot the sim_bridge node builds from its parameters (missing keys:
    BRIDGE_DEFAULTS). Shared by the node and the in-process runner."""
    c = {**BRIDGE_DEFAULTS, **cfg}
    arena = ArenaConfig(kind=c["arena"], half_size=c["arena_size"], obstacles=c["obstacles"],
                        layout_seed=c["arena_seed"])
    return make_robot(c["robot"], seed=c["seed"] if seed is None else seed,
                      control_period=c["control_period"],
                      physics_substeps=c["physics_substeps"], sensor_noise=c["sensor_noise"],
                      arena=arena)
