"""The paper's robots in ODE, built as LpzRobots builds them (no ROS import).

LpzRobots (the C++ system the paper's experiments ran in) runs on ODE. Everything here
follows its source (numbers: docs/physics.md): the contact rules of its substances
(surfaces.py), the world settings, Sphererobot3Masses with its PID slider servos
(servo.py) and Nimm2 with its Hinge2 wheel motors. The physics is libode itself
(`ode_lib`); set-up goes through ctypes, and one control period - servo forces,
collisions, contact joints, dWorldStep - runs in one numba-compiled call (`_advance`)
that calls libode's functions directly.

    world = OdeWorld(step_size=0.01)
    body = build_spherical(world, SphericalBuild())
    build_arena(world, arena)
    world.finish()
    world.advance(ctrl, n_steps)   # the robot's motors for n_steps physics steps
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numba
import numpy as np

from . import ode_lib as L
from . import scene, servo
from .robots import BodyViews, Robot, RobotConfig, SphericalRobot, TwoWheeledRobot
from .servo import S_VMAX, pid_force, spin_torque
from .surfaces import FLOOR, ROBOT_SURFACES, Substance, ode_contact, plastic, rubber

# --- the compiled control period -------------------------------------------------------

MAX_CONTACTS = 80  # per geom pair (LpzRobots' collision callback)
MAX_FEEDBACK = 256  # floor contacts per step whose forces are measured
# pose layout (as MuJoCo's arrays of the robot body): position 3, quaternion w x y z 4,
# rotation body -> world row by row 9, velocity: linear world 3, angular body 3
POSE_SIZE = 22
# diag layout: physics steps done, steps in which the robot touched no floor, speed caps
# that bound; then per robot body: the floor's vertical force in the last physics step,
# its floor contacts
D_STEPS, D_AIRBORNE, D_CAPPED, D_BODIES = 0, 1, 2, 3
PARAM_VEL2 = L.PARAM_GROUP + L.PARAM_VEL
PARAM_FMAX2 = L.PARAM_GROUP + L.PARAM_FMAX

# the libode calls of the compiled step (ode_lib.c_function) and the index of each one's
# address in the address vector (ode_lib.step_addresses)
_F = {name: i for i, name in enumerate(L.STEP)}
(F_COLLIDE, F_CONTACT, F_ATTACH, F_GEOM_BODY, F_WORLD_STEP, F_GROUP_EMPTY, F_SLIDER_POS,
 F_SLIDER_FORCE, F_GET_LIN, F_SET_LIN, F_GET_ANG, F_ADD_TORQUE, F_SET_HINGE2, F_HINGE2_RATE,
 F_FEEDBACK, F_GET_POS, F_GET_QUAT, F_GET_ROT) = (_F[n] for n in L.STEP)
_collide, _create_contact, _attach = L.STEP["dCollide"], L.STEP["dJointCreateContact"], \
    L.STEP["dJointAttach"]
_geom_body, _world_step, _group_empty = L.STEP["dGeomGetBody"], L.STEP["dWorldStep"], \
    L.STEP["dJointGroupEmpty"]
_slider_pos, _slider_force = L.STEP["dJointGetSliderPosition"], L.STEP["dJointAddSliderForce"]
_get_lin, _set_lin = L.STEP["dBodyGetLinearVel"], L.STEP["dBodySetLinearVel"]
_get_ang, _add_torque = L.STEP["dBodyGetAngularVel"], L.STEP["dBodyAddTorque"]
_set_hinge2, _hinge2_rate = L.STEP["dJointSetHinge2Param"], L.STEP["dJointGetHinge2Angle2Rate"]
_set_feedback = L.STEP["dJointSetFeedback"]
_get_pos, _get_quat, _get_rot = L.STEP["dBodyGetPosition"], L.STEP["dBodyGetQuaternion"], \
    L.STEP["dBodyGetRotation"]


@numba.njit(cache=True)
def _advance(fn, world, bodies, pairs, surf, servo_j, servo_p, servo_s, motor_j, motor_p,
             spin, ctrl, n_steps, h, clock, pose, rates, diag, buf, fb, fb_body):
    """n_steps physics steps of LpzRobots' loop: the motors act (slider servos: PID force
    and speed cap; wheel motors: target speed and torque limit), the spin damping, the
    contacts (every robot geom against every static geom, LpzRobots' surfaces), dWorldStep,
    the contact joints emptied. Then the robot body's pose and the wheel rates.
    fn: the libode addresses (ode_lib.step_addresses)."""
    buf_addr = buf.ctypes.data
    fb_addr = fb.ctypes.data
    ibuf = buf.view(np.int64)
    for _ in range(n_steps):
        t = clock[0]
        for k in range(servo_j.shape[0]):  # OneAxisServo::set (servo.pid_force)
            position = _slider_pos(fn[F_SLIDER_POS], (servo_j[k, 0],))
            force = pid_force(servo_p[k], servo_s[k], ctrl[k], position, t)
            _slider_force(fn[F_SLIDER_FORCE], (servo_j[k, 0], force))
            vmax = servo_p[k, S_VMAX]
            for side in range(1, 3):  # Primitive::limitLinearVel of both parts
                b = bodies[servo_j[k, side]]
                v = _get_lin(fn[F_GET_LIN], (b,))
                speed2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2]
                if speed2 > vmax * vmax:
                    scale = math.sqrt(speed2) / vmax
                    _set_lin(fn[F_SET_LIN], (b, v[0] / scale, v[1] / scale, v[2] / scale))
                    diag[D_CAPPED] += 1.0
        for k in range(motor_j.shape[0]):  # Nimm2::setMotorsIntern (dParamVel2, FMax2)
            y = min(max(ctrl[k], -1.0), 1.0)
            _set_hinge2(fn[F_SET_HINGE2], (motor_j[k], PARAM_VEL2, y * motor_p[k, 0]))
            _set_hinge2(fn[F_SET_HINGE2], (motor_j[k], PARAM_FMAX2, motor_p[k, 1]))
        if spin[0] > 0.0:  # Sphererobot3Masses::doInternalStuff (servo.spin_torque)
            w = _get_ang(fn[F_GET_ANG], (bodies[0],))
            _add_torque(fn[F_ADD_TORQUE], (bodies[0], 0.0, 0.0, spin_torque(spin[0], w[2])))
        diag[D_BODIES:] = 0.0
        n_fb = 0
        floor_contacts = 0
        for p in range(pairs.shape[0]):  # Simulation::nearCallback with substances
            g1 = pairs[p, 0]
            g2 = pairs[p, 1]
            # the contact geoms go into the dContact buffer's geom field (byte 120 of 248)
            n = _collide(fn[F_COLLIDE], (g1, g2, MAX_CONTACTS, buf_addr + 8 * L.C_GEOM,
                                         L.CONTACT_BYTES))
            if n <= 0:
                continue
            b1 = _geom_body(fn[F_GEOM_BODY], (g1,))
            b2 = _geom_body(fn[F_GEOM_BODY], (g2,))
            for i in range(n):
                o = L.CONTACT_SIZE * i
                ibuf[o + L.C_MODE] = np.int64(surf[p, 0])
                buf[o + L.C_MU] = surf[p, 1]
                buf[o + L.C_SOFT_ERP] = surf[p, 2]
                buf[o + L.C_SOFT_CFM] = surf[p, 3]
                buf[o + L.C_SLIP1] = surf[p, 4]
                buf[o + L.C_SLIP2] = surf[p, 4]
                c = _create_contact(fn[F_CONTACT], (world[0], world[1],
                                                    buf_addr + L.CONTACT_BYTES * i))
                _attach(fn[F_ATTACH], (c, b1, b2))
                if pairs[p, 3] == 1:  # the floor: measure its force on the robot body
                    floor_contacts += 1
                    diag[D_BODIES + 1 + 2 * pairs[p, 2]] += 1.0
                    if n_fb < fb_body.shape[0]:
                        _set_feedback(fn[F_FEEDBACK], (c, fb_addr + 8 * L.FEEDBACK_SIZE * n_fb))
                        fb_body[n_fb] = pairs[p, 2]
                        n_fb += 1
        _world_step(fn[F_WORLD_STEP], (world[0], h))
        for i in range(n_fb):
            diag[D_BODIES + 2 * fb_body[i]] += fb[L.FEEDBACK_SIZE * i + 2]  # f1.z: the floor's push
        _group_empty(fn[F_GROUP_EMPTY], (world[1],))
        clock[0] = t + h
        diag[D_STEPS] += 1.0
        if floor_contacts == 0:
            diag[D_AIRBORNE] += 1.0
    _observe(fn, bodies, motor_j, pose, rates)


@numba.njit(cache=True)
def _observe(fn, bodies, motor_j, pose, rates):
    """The robot body's pose (POSE_SIZE layout) and the wheel rates, from ODE."""
    b = bodies[0]
    p = _get_pos(fn[F_GET_POS], (b,))
    q = _get_quat(fn[F_GET_QUAT], (b,))
    r = _get_rot(fn[F_GET_ROT], (b,))  # 3 x 4, row by row
    v = _get_lin(fn[F_GET_LIN], (b,))
    w = _get_ang(fn[F_GET_ANG], (b,))
    for i in range(3):
        pose[i] = p[i]
        pose[16 + i] = v[i]
        for j in range(3):
            pose[7 + 3 * i + j] = r[4 * i + j]
    for i in range(4):
        pose[3 + i] = q[i]
    for j in range(3):  # angular velocity in the body frame: R^T w
        pose[19 + j] = r[j] * w[0] + r[4 + j] * w[1] + r[8 + j] * w[2]
    for k in range(motor_j.shape[0]):
        rates[k] = _hinge2_rate(fn[F_HINGE2_RATE], (motor_j[k],))


# --- building the world ----------------------------------------------------------------


def _rotation(axis: tuple[float, float, float], angle: float) -> np.ndarray:
    """ODE's dMatrix3 (3 x 4, row by row) of a rotation about a unit axis."""
    x, y, z = axis
    c, s = math.cos(angle), math.sin(angle)
    r = np.array([[c + x * x * (1 - c), x * y * (1 - c) - z * s, x * z * (1 - c) + y * s],
                  [y * x * (1 - c) + z * s, c + y * y * (1 - c), y * z * (1 - c) - x * s],
                  [z * x * (1 - c) - y * s, z * y * (1 - c) + x * s, c + z * z * (1 - c)]])
    out = np.zeros((3, 4))
    out[:, :3] = r
    return out.reshape(-1)


class OdeWorld:
    """An ODE world as LpzRobots sets it up (simulation.cpp): gravity -9.81, world ERP 0.3,
    CFM 1e-4, contact max correcting velocity 100, contact surface layer 1 mm, dWorldStep
    with a fixed step. Bodies, geoms and joints are added by the builders below; the robot's
    geoms collide with every static geom (the floor, walls, obstacles), never with each
    other (LpzRobots ignores collisions inside a robot's space)."""

    def __init__(self, step_size: float = 0.01):
        self.lib = L.load()
        lib = self.lib
        self.step_size = float(step_size)
        self.world = lib.dWorldCreate()
        lib.dWorldSetGravity(self.world, 0.0, 0.0, -9.81)
        lib.dWorldSetERP(self.world, 0.3)
        lib.dWorldSetCFM(self.world, 1e-4)
        lib.dWorldSetContactMaxCorrectingVel(self.world, 100.0)
        lib.dWorldSetContactSurfaceLayer(self.world, 0.001)
        self.group = lib.dJointGroupCreate(0)
        self.bodies: list[int] = []
        self.masses: list[float] = []
        self.robot_geoms: list[tuple[int, int, Substance]] = []  # geom, body index, surface
        self.static_geoms: list[tuple[int, Substance, bool]] = []  # geom, surface, floor?
        # for viewers: (name, body index, kind, neutral size, offset rotation 3 x 3, rgba)
        self.parts: list[tuple] = []
        self.servos: list[tuple[int, int, int, tuple]] = []
        self.motors: list[tuple[int, float, float]] = []
        self.spin = np.zeros(1)  # the spin damping coefficient (servo.spin_torque)
        self._mass = np.zeros(L.MASS_SIZE)
        self._keep: list[np.ndarray] = []  # arrays ODE holds pointers to

    # ---------------------------------------------------------------- primitives
    def body(self, position, mass: float, shape: str, size, direction: int = 3) -> int:
        """A body of `mass` kg distributed as a solid sphere (size: radius) or capsule
        (size: radius, length; along body axis `direction`, 1 = x), at `position`."""
        lib = self.lib
        b = lib.dBodyCreate(self.world)
        lib.dBodySetPosition(b, *map(float, position))
        m = self._mass.ctypes.data
        if shape == "sphere":
            lib.dMassSetSphere(m, mass, float(size))
        else:
            lib.dMassSetCapsule(m, mass, direction, float(size[0]), float(size[1]))
        lib.dMassAdjust(m, mass)  # (LpzRobots: a mass, not a density)
        lib.dBodySetMass(b, m)
        self.bodies.append(b)
        self.masses.append(float(mass))
        return len(self.bodies) - 1

    def geom(self, kind: str, size, substance: Substance, body: int | None = None,
             position=(0.0, 0.0, 0.0), rotation: np.ndarray | None = None,
             offset_rotation: np.ndarray | None = None, name: str = "",
             rgba=(0.6, 0.6, 0.6, 1.0), floor: bool = False) -> int:
        """A collision geom: sphere (radius), capsule (radius, length; along its z), box
        (full extents), plane; on `body` (robot) or static (position, rotation)."""
        lib = self.lib
        if kind == "sphere":
            g = lib.dCreateSphere(None, float(size))
        elif kind == "capsule":
            g = lib.dCreateCapsule(None, float(size[0]), float(size[1]))
        elif kind == "box":
            g = lib.dCreateBox(None, *map(float, size))
        else:
            g = lib.dCreatePlane(None, 0.0, 0.0, 1.0, 0.0)
        if body is not None:
            lib.dGeomSetBody(g, self.bodies[body])
            if offset_rotation is not None:
                lib.dGeomSetOffsetRotation(g, self._hold(offset_rotation))
            self.robot_geoms.append((g, body, substance))
        else:
            if kind != "plane":
                lib.dGeomSetPosition(g, *map(float, position))
                if rotation is not None:
                    lib.dGeomSetRotation(g, self._hold(rotation))
            self.static_geoms.append((g, substance, floor))
        if body is not None:
            self.part(name, body, kind, size, rgba, offset_rotation)
        return g

    def part(self, name: str, body: int, kind: str, size, rgba, offset_rotation=None) -> None:
        """A shape a viewer draws on `body` (scene.primitive's sizes)."""
        rot = None if offset_rotation is None else np.asarray(offset_rotation).reshape(3, 4)[:, :3]
        self.parts.append((name, body, kind, size, rot, tuple(rgba)))

    def _hold(self, a: np.ndarray) -> int:
        a = np.ascontiguousarray(a, dtype=np.float64)
        self._keep.append(a)
        return a.ctypes.data

    # ---------------------------------------------------------------- finishing
    def finish(self, pose: np.ndarray | None = None, rates: np.ndarray | None = None) -> None:
        """The tables the compiled step reads; call once everything is built. pose
        (POSE_SIZE) and rates (one per wheel motor): arrays to keep the robot body's state
        in (default: new ones)."""
        h = self.step_size
        pairs, surf = [], []
        for g, b, s in self.robot_geoms:
            for sg, ss, floor in self.static_geoms:
                pairs.append((g, sg, b, int(floor)))
                surf.append(ode_contact(s, ss, h))
        self.pairs = np.array(pairs, dtype=np.int64).reshape(-1, 4)
        self.surf = np.array(surf, dtype=np.float64).reshape(-1, 5)
        self.world_ids = np.array([self.world, self.group], dtype=np.int64)
        self.body_ids = np.array(self.bodies, dtype=np.int64)
        self.servo_j = np.array([s[:3] for s in self.servos], dtype=np.int64).reshape(-1, 3)
        self.servo_p = np.array([s[3] for s in self.servos],
                                dtype=np.float64).reshape(-1, servo.SERVO_PARAMS)
        self.servo_s = np.zeros((len(self.servos), servo.SERVO_STATE))
        servo.reset_state(self.servo_s)
        self.motor_j = np.array([m[0] for m in self.motors], dtype=np.int64)
        self.motor_p = np.array([m[1:] for m in self.motors], dtype=np.float64).reshape(-1, 2)
        self.clock = np.zeros(1)
        self.pose = np.zeros(POSE_SIZE) if pose is None else pose
        self.rates = np.zeros(len(self.motors)) if rates is None else rates
        self.diag = np.zeros(D_BODIES + 2 * len(self.bodies))
        self.buf = np.zeros(MAX_CONTACTS * L.CONTACT_SIZE)
        self.fb = np.zeros(MAX_FEEDBACK * L.FEEDBACK_SIZE)
        self.fb_body = np.zeros(MAX_FEEDBACK, dtype=np.int64)
        self.functions = L.step_addresses()
        _observe(self.functions, self.body_ids, self.motor_j, self.pose, self.rates)

    def advance(self, ctrl: np.ndarray, n_steps: int) -> None:
        """n_steps physics steps with the robot's motors at ctrl (m,), in [-1, 1]."""
        _advance(self.functions, self.world_ids, self.body_ids, self.pairs, self.surf,
                 self.servo_j, self.servo_p, self.servo_s, self.motor_j, self.motor_p,
                 self.spin, ctrl, n_steps, self.step_size, self.clock, self.pose,
                 self.rates, self.diag, self.buf, self.fb, self.fb_body)

    @property
    def time(self) -> float:
        return float(self.clock[0])

    def floor_load(self) -> np.ndarray:
        """Vertical force of the floor on each body in the last physics step, N."""
        return self.diag[D_BODIES::2].copy()

    def close(self) -> None:
        """Free the ODE objects (the world owns its bodies and joints)."""
        lib = getattr(self, "lib", None)
        if lib is None or not getattr(self, "world", None):
            return
        for g, *_ in self.robot_geoms:
            lib.dGeomDestroy(g)
        for g, *_ in self.static_geoms:
            lib.dGeomDestroy(g)
        lib.dJointGroupDestroy(self.group)
        lib.dWorldDestroy(self.world)
        self.world = None

    def __del__(self):
        self.close()


# --- the robots ------------------------------------------------------------------------


@dataclass(frozen=True)
class SphericalBuild:
    """Sphererobot3Masses' configuration (sphererobot3masses.h, default conf)."""

    diameter: float = 1.0
    shell_mass: float = 0.3
    pendular_mass: float = 1.0
    pendular_range: float = 0.2  # of the diameter
    motor_power_factor: float = 100.0  # servo KP = pendular mass * this
    substance: Substance = plastic(0.8)
    start_height: float = 0.0  # the shell's bottom above the floor, m


def build_spherical(world: OdeWorld, c: SphericalBuild) -> None:
    """The shell (a solid sphere with one collision sphere), three masses (no collision
    geometry) on sliders along the shell's body axes through its centre, each driven by
    a PID position servo (servo.pid_force: KP = mass * power factor; the speed of both
    parts capped at 10 m/s; stops at 1.3 x the range, stop ERP 0.9, stop CFM 0.1, slider
    CFM 0.001), and the spin damping about the vertical (servo.spin_torque)."""
    lib = world.lib
    r = c.diameter / 2
    centre = (0.0, 0.0, r + c.start_height)
    shell = world.body(centre, c.shell_mass, "sphere", r)
    world.geom("sphere", r, c.substance, body=shell, name="shell",
               rgba=(0.85, 0.75, 0.2, 0.35))
    reach = c.diameter * c.pendular_range
    for axis in range(3):
        mass = world.body(centre, c.pendular_mass, "sphere", c.diameter / 14)
        world.part(f"mass{axis + 1}", mass, "sphere", c.diameter / 14,
                   [(0.9, 0.1, 0.1, 1.0), (0.1, 0.8, 0.1, 1.0), (0.1, 0.2, 0.9, 1.0)][axis])
        j = lib.dJointCreateSlider(world.world, None)
        lib.dJointAttach(j, world.bodies[shell], world.bodies[mass])
        lib.dJointSetSliderAxis(j, *(1.0 if i == axis else 0.0 for i in range(3)))
        lib.dJointSetSliderParam(j, L.PARAM_STOP_CFM, 0.1)
        lib.dJointSetSliderParam(j, L.PARAM_STOP_ERP, 0.9)
        lib.dJointSetSliderParam(j, L.PARAM_CFM, 0.001)
        lib.dJointSetSliderParam(j, L.PARAM_LO_STOP, -reach * servo.STOP_FACTOR)
        lib.dJointSetSliderParam(j, L.PARAM_HI_STOP, reach * servo.STOP_FACTOR)
        kp = c.pendular_mass * c.motor_power_factor
        world.servos.append((j, shell, mass, servo.servo_params(reach, kp)))
    world.spin[0] = servo.SPIN_DAMPING * c.substance.roughness


@dataclass(frozen=True)
class TwoWheeledBuild:
    """Nimm2's default configuration (nimm2.h): size 1, sphere wheels, no bumpers."""

    speed: float = 12.0  # rad/s at |y| = 1
    max_torque: float = 5.0  # N m (force 5 x size^2)
    body_mass: float = 4.0
    wheel_mass: float = 0.2
    wheel_slip: float = 0.0


def build_twowheeled(world: OdeWorld, c: TwoWheeledBuild) -> None:
    """The body (a capsule of radius 0.25 m and length 0.5 m along the driving direction,
    plastic) and two sphere wheels (radius 0.25 m, rubber 40) at y = +-0.35 m on Hinge2
    joints whose steering axis is locked by stops (lo = hi = 0) and whose wheel axis carries
    a velocity motor (target y * speed, torque limit). Placed as Nimm2::placeIntern does:
    centre 0.3 m above the floor, so it settles from 5 cm. The wheel axis is -y: ODE's
    Hinge2 rate is body 1's rotation relative to body 2's, so a positive command (and
    reading) turns the wheel forward and the robot drives along +x, motor 0 the left
    wheel."""
    lib = world.lib
    z = 0.3
    body = world.body((0.0, 0.0, z), c.body_mass, "capsule", (0.25, 0.5), direction=1)
    world.geom("capsule", (0.25, 0.5), plastic(0.8), body=body,
               offset_rotation=_rotation((0.0, 1.0, 0.0), math.pi / 2), name="body",
               rgba=(0.2, 0.4, 0.8, 1.0))
    tyre = replace(rubber(40.0), slip=c.wheel_slip)  # Nimm2's wheels
    for side, name in ((1.0, "wheel_left"), (-1.0, "wheel_right")):
        anchor = (0.0, side * 0.35, z)
        wheel = world.body(anchor, c.wheel_mass, "sphere", 0.25)
        world.geom("sphere", 0.25, tyre, body=wheel, name=name, rgba=(0.15, 0.15, 0.15, 1))
        j = lib.dJointCreateHinge2(world.world, None)
        lib.dJointAttach(j, world.bodies[body], world.bodies[wheel])
        lib.dJointSetHinge2Anchor(j, *anchor)
        axes = world._hold(np.array([0.0, 0.0, 1.0, 0.0, 0.0, -1.0, 0.0, 0.0]))
        lib.dJointSetHinge2Axes(j, axes, axes + 32)
        lib.dJointSetHinge2Param(j, L.PARAM_LO_STOP, 0.0)
        lib.dJointSetHinge2Param(j, L.PARAM_HI_STOP, 0.0)
        world.motors.append((j, c.speed, c.max_torque))


def build_arena(world: OdeWorld, arena) -> None:
    """The floor (a plane) and the arena's walls and obstacles (static boxes), plastic 0.8
    as LpzRobots' ground and obstacles; `arena`: robots.ArenaConfig."""
    world.geom("plane", None, FLOOR, floor=True)
    for name, kind, size, pos, yaw, _rgba in arena.boxes():
        world.geom(kind, size, FLOOR, position=pos, rotation=_rotation((0, 0, 1), yaw),
                   name=name)


# --- the robots behind the Robot interface ---------------------------------------------

class OdeRobot(Robot):
    """A robot in an ODE world, stepped `substeps` physics steps per control period (by
    default LpzRobots' 10 ms step: its contacts' ERP and CFM assume it). reset() builds the
    world anew: the same start, bit for bit."""

    physics = "ode"

    def _build(self) -> None:
        L.load()  # OdeUnavailable, naming the package, where libode is missing
        c = self.config
        self.substeps = int(c.physics_substeps or max(1, round(c.control_period / servo.LPZ_STEP)))
        self.step_size = self.control_period / self.substeps
        self._pose = np.zeros(POSE_SIZE)
        self._rates = np.zeros(self.m if self.kind == "twowheeled" else 0)
        p = self._pose
        self.body_views = BodyViews(p[0:3], p[3:7], p[7:16], p[16:22])
        self.world: OdeWorld | None = None

    def _reset_physics(self) -> None:
        if self.world is not None:
            self.world.close()
        w = OdeWorld(self.step_size)
        self._build_robot(w)
        build_arena(w, self.arena)
        w.finish(self._pose, self._rates)
        self.world = w

    def _build_robot(self, world: OdeWorld) -> None:
        raise NotImplementedError

    def _advance(self, motors: np.ndarray) -> None:
        self.world.advance(motors, self.substeps)

    @property
    def time(self) -> float:
        return self.world.time

    def _moving_shapes(self) -> list[scene.Shape]:
        lib, out = self.world.lib, []
        for name, body, kind, size, offset, rgba in self.world.parts:
            b = self.world.bodies[body]
            p, r = lib.dBodyGetPosition(b), lib.dBodyGetRotation(b)
            rot = np.array([[r[4 * i + j] for j in range(3)] for i in range(3)])
            if offset is not None:
                rot = rot @ offset
            out.append(scene.primitive(name, kind, (p[0], p[1], p[2]), rot, size, rgba))
        return out

    def floor_loads(self) -> dict[str, float]:
        """Vertical force of the floor on each robot body in the last physics step, N
        (by the name of the body's first part)."""
        names = {}
        for name, body, *_ in self.world.parts:
            names.setdefault(body, name)
        loads = self.world.floor_load()
        return {names[b]: float(loads[b]) for b in sorted(names) if b < len(loads)}

    @property
    def weight(self) -> float:
        return 9.81 * sum(self.world.masses)

    @property
    def airborne_steps(self) -> int:
        """Physics steps so far in which no part of the robot touched the floor."""
        return int(self.world.diag[D_AIRBORNE])


class OdeSpherical(SphericalRobot, OdeRobot):
    def _build_robot(self, world: OdeWorld) -> None:
        c = self.config
        build_spherical(world, SphericalBuild(pendular_range=c.pendular_range,
                                              motor_power_factor=c.motor_power,
                                              substance=ROBOT_SURFACES[c.substance]))


class OdeTwoWheeled(TwoWheeledRobot, OdeRobot):
    def _build_robot(self, world: OdeWorld) -> None:
        build_twowheeled(world, TwoWheeledBuild())

    def wheel_speeds(self) -> np.ndarray:
        return self._rates.copy()


BODIES = {"spherical": OdeSpherical, "twowheeled": OdeTwoWheeled}


def warm_up() -> None:
    """Compile (first time) or load the compiled step (numba cache)."""
    for kind in BODIES:
        robot = BODIES[kind](RobotConfig(robot=kind, physics="ode", arena="walls"))
        robot.step(np.zeros(robot.m))


__all__ = ["OdeWorld", "SphericalBuild", "TwoWheeledBuild", "build_spherical", "build_twowheeled",
           "build_arena", "OdeRobot", "OdeSpherical", "OdeTwoWheeled", "BODIES", "warm_up"]
