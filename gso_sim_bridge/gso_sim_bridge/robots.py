"""The robots, shaped like simulation environments, on either physics engine (no ROS).

    robot = registry.make_robot("spherical", physics="ode", arena="none", seed=1)
    x = robot.reset(seed=1)        # (n,) sensors
    x = robot.step(y)              # y: (m,) motors in [-1, 1]; one control period
    robot.ground_truth()           # position, orientation, velocities (world and body)
    robot.odometry()               # orientation and body-frame twist as plain floats

Robots: SPHERICAL (LpzRobots' Sphererobot3Masses: a ball with three internal masses;
motors = mass target positions, sensors = world z-component of each body axis) and
TwoWheeled (LpzRobots' Nimm2: differential drive; motors = desired wheel speeds, sensors
= measured wheel speeds). Engines: `ode` (libode, built as LpzRobots builds them:
ode_robots.py) and `mujoco` (MJCF models in models/, calibrated against the ODE ones:
mujoco_robots.py). Both give the same sensors, motors, odometry and measures, from the
same seeds; the arena (walls, obstacles) is one description for both (ArenaConfig.boxes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from gso_msgs_py.spec import Param

from . import scene
from .errors import PhysicsDiverged

ARENAS = ("none", "walls", "cluttered")
PHYSICS = ("mujoco", "ode")
SUBSTANCES = ("plastic", "foam")
# A world beyond these has diverged (Robot.step): no robot here gets 1000 km from its start
# (the 2007 ball rolls at up to ~9 m/s: 10 km in 20 min, 300 km in a 10-hour soak; a limit
# of 10 km ended such runs), goes 100 m/s, or spins at 1000 rad/s (16 000 rpm). An ODE step
# of a second with bang-bang motors put the ball at 5e6 m with every value finite.
DIVERGED_POSITION = 1e6  # m
DIVERGED_SPEED = 100.0  # m/s
DIVERGED_SPIN = 1e3  # rad/s
_POSITION2, _SPEED2, _SPIN2 = DIVERGED_POSITION ** 2, DIVERGED_SPEED ** 2, DIVERGED_SPIN ** 2
MAX_PHYSICS_STEP = 0.02  # s: ODE's LpzRobots step is 10 ms, MuJoCo's model step 2.5 ms
WALL_RGBA = (0.55, 0.45, 0.35, 1.0)
OBSTACLE_RGBA = (0.45, 0.55, 0.65, 1.0)
ROBOT_NAMES = ("spherical", "twowheeled", "mjcf")  # (their classes: registry.py)

# The parameters that define a simulated robot: the one place of their defaults, bounds
# and meanings. RobotConfig and ArenaConfig check their fields with these; the sim_bridge
# node declares them (bridge_params.PARAMS) and docs/parameters.md lists them.
ROBOT_PARAMS = (
    Param("robot", "spherical", "robot model", choices=ROBOT_NAMES, read_only=True),
    Param("model", "", "robot mjcf: the MJCF file, a path or PACKAGE:PATH in an "
          "installed Python package (gymnasium:envs/mujoco/assets/ant.xml); motors: its "
          "actuators as position servos, sensors: their joints' positions", read_only=True),
    Param("physics", "mujoco", "physics engine: mujoco | ode (libode, LpzRobots' engine, "
          "its robots built as LpzRobots builds them)", choices=PHYSICS, read_only=True),
    Param("arena", "none", "arena: none | walls | cluttered", choices=ARENAS,
          read_only=True),
    Param("arena_size", 5.0, "half side length of the square arena, m", 2.5, 100.0,
          read_only=True),
    Param("obstacles", 12, "number of obstacles in the cluttered arena", 0, 200,
          read_only=True),
    Param("arena_seed", 0, "seed of the obstacle layout", 0, 2**31 - 1, read_only=True),
    Param("seed", 0, "seed of the sensor noise (used at start and by ~/reset)", 0,
          2**31 - 1),
    Param("control_period", 0.01, "control period, s (one sensor message each)", 1e-4, 1.0,
          read_only=True),
    Param("physics_substeps", 0, "physics steps per control period (0: the engine's step: "
          "MuJoCo 2.5 ms, ODE 10 ms as LpzRobots)", 0, 1000, read_only=True),
    Param("sensor_noise", 0.05, "sigma of the coloured uniform sensor noise", 0.0, 1.0,
          read_only=True),
    Param("noise_tau", 0.1, "tau of the coloured noise (LpzRobots: 0.1; the 2007 reward "
          "runs: 0.25)", 1e-3, 1.0, read_only=True),
    Param("pendular_range", 0.2, "spherical: reach of each mass along its axis, in "
          "diameters (LpzRobots' pendularrange)", 0.01, 0.4, read_only=True),
    Param("motor_power", 100.0, "spherical: servo gain per kg of mass, N/m, also its force "
          "limit per kg (LpzRobots' motorpowerfactor)", 1.0, 1000.0, read_only=True),
    Param("substance", "plastic", "spherical: the shell's surface, plastic (LpzRobots' "
          "default) | foam (the 2007 reward runs; physics ode)", choices=SUBSTANCES,
          read_only=True),
)
_SPEC = {p.name: p for p in ROBOT_PARAMS}
BRIDGE_DEFAULTS = {p.name: p.default for p in ROBOT_PARAMS}


@dataclass(frozen=True)
class ArenaConfig:
    """Square arena of side 2*half_size, closed by walls; `cluttered` adds
    `obstacles` boxes placed by `layout_seed` (same seed, same arena), none
    within `clearance` of the start position."""

    kind: str = _SPEC["arena"].default
    half_size: float = _SPEC["arena_size"].default  # m; TwoWheeled (1.1 m wide): ~9 lengths
    obstacles: int = _SPEC["obstacles"].default
    layout_seed: int = _SPEC["arena_seed"].default
    clearance: float = 1.5  # m around the start
    wall_height: float = 0.5

    def __post_init__(self):
        for name, value in (("arena", self.kind), ("arena_size", self.half_size),
                            ("obstacles", self.obstacles), ("arena_seed", self.layout_seed)):
            _SPEC[name].check(value)

    def boxes(self) -> list[tuple[str, str, tuple, tuple, float, tuple]]:
        """The arena's static boxes, the one description both engines build and every
        viewer draws: (name, "box", full extents x y z, centre, yaw, rgba)."""
        if self.kind == "none":
            return []
        s, t, hgt = self.half_size, 0.1, self.wall_height
        out = [("wall_n", "box", (2 * s + 4 * t, 2 * t, hgt), (0.0, s + t, hgt / 2), 0.0,
                WALL_RGBA),
               ("wall_s", "box", (2 * s + 4 * t, 2 * t, hgt), (0.0, -s - t, hgt / 2), 0.0,
                WALL_RGBA),
               ("wall_e", "box", (2 * t, 2 * s, hgt), (s + t, 0.0, hgt / 2), 0.0, WALL_RGBA),
               ("wall_w", "box", (2 * t, 2 * s, hgt), (-s - t, 0.0, hgt / 2), 0.0, WALL_RGBA)]
        if self.kind == "cluttered":
            for i, (x, y, sx, sy, yaw) in enumerate(self.obstacle_layout()):
                out.append((f"obstacle{i}", "box", (2 * sx, 2 * sy, hgt), (x, y, hgt / 2), yaw,
                            OBSTACLE_RGBA))
        return out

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
    """The robot body's state as the engine keeps it (views, float64, contiguous: checked
    when the robot is built): position (3, world), orientation quaternion w, x, y, z (4),
    rotation matrix body -> world row by row (9), velocity (6: linear in the world frame,
    angular in the body frame). MuJoCo's own arrays, or the ODE robot's pose vector."""
    xpos: np.ndarray
    xquat: np.ndarray
    xmat: np.ndarray
    qvel: np.ndarray


@dataclass(frozen=True)
class RobotConfig:
    """Everything that defines a simulated robot, validated once (ValueError with the
    reason). physics_substeps 0: the engine's own step (MuJoCo: the model's 2.5 ms; ODE:
    LpzRobots' 10 ms). pendular_range, motor_power and substance are SPHERICAL's
    (Sphererobot3Masses' pendularrange, motorpowerfactor and its surface: plastic, as in
    2012, or foam, as in the 2007 reward runs)."""

    robot: str = _SPEC["robot"].default
    physics: str = _SPEC["physics"].default
    arena: ArenaConfig = field(default_factory=ArenaConfig)
    seed: int = _SPEC["seed"].default
    control_period: float = _SPEC["control_period"].default
    physics_substeps: int = _SPEC["physics_substeps"].default
    sensor_noise: float = _SPEC["sensor_noise"].default
    noise_tau: float = _SPEC["noise_tau"].default
    pendular_range: float = _SPEC["pendular_range"].default
    motor_power: float = _SPEC["motor_power"].default
    substance: str = _SPEC["substance"].default
    model: str = _SPEC["model"].default  # robot mjcf: a path, or PACKAGE:PATH in a package

    def __post_init__(self):
        for name in ("robot", "physics", "seed", "control_period", "physics_substeps",
                     "sensor_noise", "noise_tau", "pendular_range", "motor_power",
                     "substance", "model"):
            _SPEC[name].check(getattr(self, name))  # (the bounds: ROBOT_PARAMS)
        if self.robot == "mjcf" and self.physics != "mujoco":
            raise ValueError("robot mjcf (a model file of your own) runs on physics mujoco")
        if isinstance(self.arena, str):
            object.__setattr__(self, "arena", ArenaConfig(kind=self.arena))
        if self.physics_substeps and \
                self.control_period / self.physics_substeps > MAX_PHYSICS_STEP:
            raise ValueError(
                f"a physics step of control_period / physics_substeps = "
                f"{self.control_period / self.physics_substeps:g} s is longer than "
                f"{MAX_PHYSICS_STEP:g} s: no robot here is stable at it (raise "
                f"physics_substeps to >= {math.ceil(self.control_period / MAX_PHYSICS_STEP)}, "
                "or 0: the engine's step)")


class Robot:
    """A simulated robot stepped one control period at a time. The engine classes
    (mujoco_robots, ode_robots) provide _advance (apply the clipped motors for one
    control period), _reset_physics, _moving_shapes and time; the robot classes (below)
    the sensors."""

    kind = ""
    physics = ""
    # the behaviour measures that make sense for this robot (gso_experiments.metrics):
    # "rolling_axis" = share of time per body axis of rotation (a rolling robot);
    # "coverage" = the coverage count at several cell sizes and windows (a driving robot)
    measures: tuple[str, ...] = ()
    sensor_names: tuple[str, ...] = ()
    motor_names: tuple[str, ...] = ()

    def __init__(self, config: RobotConfig):
        self.config = config
        self.arena = config.arena
        self.control_period = float(config.control_period)
        self.m = len(self.motor_names)
        self.n = len(self.sensor_names)
        self._build()  # the engine's world; sets self.body_views
        for a, size in zip(self.body_views, (3, 4, 9, 6), strict=True):
            if not (a.dtype == np.float64 and a.shape == (size,) and a.flags.c_contiguous):
                raise ValueError("the engine's body state is not a contiguous float64 vector")
        self.noise = ColouredNoise(self.n, config.sensor_noise, config.noise_tau,
                                   seed=config.seed)
        self.seed = int(config.seed)
        self.steps = 0
        self.reset(self.seed)

    # -------------------------------------------------------------- interface
    def reset(self, seed: int | None = None) -> np.ndarray:
        """Back to the start pose at rest; reseeds the sensor noise."""
        if seed is not None:
            self.seed = int(seed)
        self._reset_physics()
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
        self._advance(self._motors)
        xpos, _, _, qvel = self.body_views
        # (NaN fails every comparison: a non-finite state is caught by the same test;
        # plain floats: 0.4 us a step, NumPy's dot products 3 us)
        p, v = xpos.tolist(), qvel.tolist()
        if not (p[0] * p[0] + p[1] * p[1] + p[2] * p[2] < _POSITION2
                and v[0] * v[0] + v[1] * v[1] + v[2] * v[2] < _SPEED2
                and v[3] * v[3] + v[4] * v[4] + v[5] * v[5] < _SPIN2) or self._unstable():
            raise PhysicsDiverged(
                f"the {self.physics} world diverged at t = {self.time:.2f} s (position "
                f"{np.round(xpos, 1).tolist()} m, speed {np.linalg.norm(qvel[:3]):.3g} m/s, "
                f"spin {np.linalg.norm(qvel[3:]):.3g} rad/s): beyond what the body can reach")
        self.steps += 1
        return self.sensors()

    def sensors(self) -> np.ndarray:
        """Current sensor values (n,) with noise (advances the noise process)."""
        return self.clean_sensors() + self.noise.sample()

    @property
    def motors(self) -> np.ndarray:
        """The (clipped) motor values last applied."""
        return self._motors.copy()

    def ground_truth(self) -> GroundTruth:
        xpos, xquat, xmat, qvel = self.body_views
        rot = xmat.reshape(3, 3).copy()
        lin_w = qvel[:3].copy()
        ang_b = qvel[3:6].copy()
        return GroundTruth(time=self.time, position=xpos.copy(),
                           quaternion=xquat.copy(), rotation=rot,
                           linear_velocity=lin_w, angular_velocity=rot @ ang_b,
                           linear_velocity_body=np.array(self.odometry()[1]),
                           angular_velocity_body=ang_b)

    def odometry(self) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
        """(quaternion w, x, y, z; linear velocity in the body frame; angular velocity in
        the body frame), plain floats: what the bridge publishes as nav_msgs/Odometry and
        what the in-process runner gives a teacher - one computation for both, so the two
        agree bit for bit. The body-frame velocity is R^T v, summed in row order. (Plain
        floats, not NumPy: it runs at every step of a reward run, and for 3 x 3 numbers
        Python's arithmetic is quicker than a NumPy or numba call - and the bridge then
        needs no numba, 0.5 s of CPU at its start.)"""
        _, xquat, xmat, qvel = self.body_views
        q, m, v = xquat.tolist(), xmat.tolist(), qvel.tolist()
        vx, vy, vz = v[0], v[1], v[2]
        return (tuple(q), (m[0] * vx + m[3] * vy + m[6] * vz, m[1] * vx + m[4] * vy + m[7] * vz,
                           m[2] * vx + m[5] * vy + m[8] * vz), (v[3], v[4], v[5]))

    def shapes(self, static: bool) -> list[scene.Shape]:
        """What a viewer draws: the arena's boxes (static) or the robot's parts where
        they are now, from the one scene description of both engines."""
        if static:
            return [scene.Shape(name, kind, pos, scene.yaw_quaternion(yaw), size, rgba)
                    for name, kind, size, pos, yaw, rgba in self.arena.boxes()]
        return self._moving_shapes()

    def body_axes(self, length: float = 0.6):
        """(start, end, rgba) of the robot body's three axes (red x, green y, blue z)."""
        xpos, _, xmat, _ = self.body_views
        return scene.axes(xpos, xmat.reshape(3, 3), length)

    # ------------------------------------------------------------ per engine
    time: float

    def _build(self) -> None:
        raise NotImplementedError

    def _reset_physics(self) -> None:
        raise NotImplementedError

    def _advance(self, motors: np.ndarray) -> None:
        raise NotImplementedError

    def _moving_shapes(self) -> list[scene.Shape]:
        raise NotImplementedError

    def _unstable(self) -> bool:
        """The engine's own finding that the last step was not physics (MuJoCo's)."""
        return False

    def clean_sensors(self) -> np.ndarray:
        raise NotImplementedError


class SphericalRobot(Robot):
    """Ball with three internal masses (Sphererobot3Masses). Motor i: target position of
    mass i on body axis i, -y_i * pendular_range * diameter (LpzRobots' slider servo: the
    slider position is the shell's offset from the mass, so a positive command moves the
    mass towards -axis i). Sensor i: world z-component of body axis i, in [-1, 1]."""

    kind = "spherical"
    measures = ("rolling_axis",)
    sensor_names = ("axis1_z", "axis2_z", "axis3_z")
    motor_names = ("mass1", "mass2", "mass3")

    def clean_sensors(self) -> np.ndarray:
        return self.body_views.xmat[6:9].copy()

    def sensors(self) -> np.ndarray:
        # = clean_sensors() + noise, without the copy (the sum is a new array)
        return self.body_views.xmat[6:9] + self.noise.sample()


class TwoWheeledRobot(Robot):
    """Differential drive (Nimm2). Motor i: desired wheel angular velocity y_i * 12 rad/s.
    Sensor i: measured wheel angular velocity / 12 rad/s."""

    kind = "twowheeled"
    measures = ("coverage",)
    sensor_names = ("wheel_left_speed", "wheel_right_speed")
    motor_names = ("wheel_left", "wheel_right")
    max_speed = 12.0  # rad/s at |y| = 1

    def clean_sensors(self) -> np.ndarray:
        return self.wheel_speeds() / self.max_speed

    def wheel_speeds(self) -> np.ndarray:
        """(2,) measured wheel angular velocities, rad/s (engine)."""
        raise NotImplementedError


def config_from_params(cfg: dict, seed: int | None = None) -> RobotConfig:
    """The RobotConfig of the sim_bridge node's parameters (missing keys:
    BRIDGE_DEFAULTS)."""
    c = {**BRIDGE_DEFAULTS, **cfg}
    arena = ArenaConfig(kind=c["arena"], half_size=c["arena_size"], obstacles=c["obstacles"],
                        layout_seed=c["arena_seed"])
    return RobotConfig(robot=c["robot"], physics=c["physics"], arena=arena,
                       seed=c["seed"] if seed is None else seed,
                       control_period=c["control_period"],
                       physics_substeps=c["physics_substeps"], sensor_noise=c["sensor_noise"],
                       noise_tau=c["noise_tau"], pendular_range=c["pendular_range"],
                       motor_power=c["motor_power"], substance=c["substance"],
                       model=c["model"])


__all__ = ["ArenaConfig", "BodyViews", "ColouredNoise", "GroundTruth", "Robot", "RobotConfig",
           "SphericalRobot", "TwoWheeledRobot", "config_from_params", "BRIDGE_DEFAULTS",
           "PHYSICS", "ROBOT_NAMES", "ROBOT_PARAMS", "replace"]
