"""The robots in MuJoCo (no ROS import): the MJCF models of models/*.xml, with the arena
(robots.ArenaConfig.boxes) added at the `<!-- ARENA -->` marker. Where MuJoCo needs
numbers other than LpzRobots' to move alike, the model file says why (docs/physics.md:
the calibration against the ODE robots)."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numba
import numpy as np

from . import scene, servo
from .robots import BodyViews, Robot, SphericalRobot, TwoWheeledRobot
from .servo import pid_force, spin_torque
from .surfaces import FLOOR, ROBOT_SURFACES, friction, friction_force, plastic, rubber

MODEL_DIR = Path(__file__).resolve().parent / "models"
ARENA_MARKER = "<!-- ARENA -->"
# MuJoCo geom type -> the engine-neutral shape (robots.scene)
_KINDS = {int(mujoco.mjtGeom.mjGEOM_SPHERE): "sphere", int(mujoco.mjtGeom.mjGEOM_BOX): "box",
          int(mujoco.mjtGeom.mjGEOM_CYLINDER): "cylinder",
          int(mujoco.mjtGeom.mjGEOM_CAPSULE): "capsule",
          int(mujoco.mjtGeom.mjGEOM_ELLIPSOID): "sphere"}


def arena_xml(arena) -> str:
    """The arena's boxes as MJCF geoms of the world body (collision class 2)."""
    out = []
    for name, _kind, size, pos, yaw, rgba in arena.boxes():
        half = " ".join(f"{s / 2:.4f}" for s in size)
        where = " ".join(f"{p:.4f}" for p in pos)
        colour = " ".join(f"{c:g}" for c in rgba)
        out.append(f'<geom name="{name}" type="box" pos="{where}" size="{half}" '
                   f'euler="0 0 {yaw:.4f}" contype="2" conaffinity="2" rgba="{colour}"/>')
    return "\n    ".join(out)


class MujocoRobot(Robot):
    """A robot as a MuJoCo model stepped `substeps` physics steps per control period."""

    physics = "mujoco"
    model_file = ""
    ctrl_scale = 1.0
    model_values: dict[str, str] = {}

    def _build(self) -> None:
        xml = (MODEL_DIR / self.model_file).read_text()
        for key, value in self.model_values.items():
            xml = xml.replace(key, value)
        self.model = mujoco.MjModel.from_xml_string(xml.replace(ARENA_MARKER,
                                                                arena_xml(self.arena)))
        self._set_steps(self.model)
        self._configure(self.model)
        self.data = mujoco.MjData(self.model)
        self.body_id = self.model.body("robot").id
        # views into MuJoCo's arrays (they live as long as self.data), read at every step
        # by compiled code called without numba's type dispatch (checked by Robot)
        d, b = self.data, self.body_id
        self.body_views = BodyViews(d.xpos[b], d.xquat[b], d.xmat[b], d.qvel[0:6])

    def _set_steps(self, model: mujoco.MjModel) -> None:
        """substeps physics steps per control period (the config's, or as many of the
        model's own step as fit); the physics step follows: substeps * timestep == period."""
        c = self.config
        self.substeps = int(c.physics_substeps or max(1, round(c.control_period /
                                                             model.opt.timestep)))
        model.opt.timestep = self.control_period / self.substeps

    def _configure(self, model: mujoco.MjModel) -> None:
        """Robot-specific changes of the loaded model from the config."""

    def _reset_physics(self) -> None:
        mujoco.mj_resetData(self.model, self.data)
        mujoco.mj_forward(self.model, self.data)
        self._bad_steps = 0
        self._badqacc = self.data.warning[int(mujoco.mjtWarning.mjWARN_BADQACC)]

    def _unstable(self) -> bool:
        """MuJoCo found the acceleration not finite and reset the state itself (its
        BADQACC warning): the robot is back at the start, which is not physics either."""
        bad = self._badqacc.number
        if bad == self._bad_steps:
            return False
        self._bad_steps = bad
        return True

    def _advance(self, motors: np.ndarray) -> None:
        np.multiply(motors, self.ctrl_scale, out=self.data.ctrl)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)

    @property
    def time(self) -> float:
        return float(self.data.time)

    def _moving_shapes(self) -> list[scene.Shape]:
        m, d = self.model, self.data
        out = []
        for g in range(m.ngeom):
            kind = _KINDS.get(int(m.geom_type[g]))
            if kind is None or int(m.geom_bodyid[g]) == 0:
                continue  # planes and meshes are not drawn; the arena is ArenaConfig's
            size = m.geom_size[g]
            neutral = {"sphere": size[0], "box": 2 * size[:3]}.get(kind, (size[0], 2 * size[1]))
            mat = int(m.geom_matid[g])
            rgba = m.mat_rgba[mat] if mat >= 0 else m.geom_rgba[g]
            out.append(scene.primitive(m.geom(g).name or f"geom{g}", kind, d.geom_xpos[g],
                                       d.geom_xmat[g].reshape(3, 3), neutral, rgba))
        return out

    def floor_loads(self) -> dict[str, float]:
        """Normal force of the floor on each robot geom now, N (by geom name)."""
        m, d, f = self.model, self.data, np.zeros(6)
        loads: dict[str, float] = {}
        for i in range(d.ncon):
            c = d.contact[i]
            if 0 not in (c.geom1, c.geom2):  # geom 0 is the floor
                continue
            mujoco.mj_contactForce(m, d, i, f)
            name = m.geom(c.geom2 if c.geom1 == 0 else c.geom1).name
            loads[name] = loads.get(name, 0.0) + f[0]
        return loads

    @property
    def weight(self) -> float:
        return float(sum(self.model.body_mass) * 9.81)


@numba.njit(cache=True)
def _servo_tick(servo_p, servo_s, motors, qpos, qadr, t, ctrl, xmat, qvel, spin, xfrc):
    """SPHERICAL's control code for one servo tick (servo.py): each slider's PID force
    (LpzRobots' slider position is -qpos: the shell's offset from the mass; its force
    pushes the mass along -axis, so the motor gets -F), and the spin damping torque."""
    for k in range(qadr.shape[0]):
        ctrl[k] = -pid_force(servo_p[k], servo_s[k], motors[k], -qpos[qadr[k]], t)
    w_z = xmat[6] * qvel[3] + xmat[7] * qvel[4] + xmat[8] * qvel[5]  # (R w_body)_z
    xfrc[5] = spin_torque(spin, w_z)


class MujocoSpherical(SphericalRobot, MujocoRobot):
    """The masses' servo is LpzRobots' PID (servo.py), run every 10 ms of simulated time
    as in LpzRobots; between two runs its force is held for the MuJoCo substeps."""

    model_file = "spherical.xml"

    def _configure(self, model: mujoco.MjModel) -> None:
        c = self.config
        surface = ROBOT_SURFACES[c.substance]
        # the shell's friction against the floor (its softness and slip stay MuJoCo's)
        model.geom_friction[model.geom("shell").id, 0] = friction(surface, FLOOR)[0]
        reach = c.pendular_range  # x the diameter, 1 m
        for i in range(3):
            model.jnt_range[model.joint(f"slider{i + 1}").id] = (-servo.STOP_FACTOR * reach,
                                                                 servo.STOP_FACTOR * reach)
        self._qadr = np.array([model.joint(f"slider{i + 1}").qposadr[0] for i in range(3)])
        self._servo_p = np.array([servo.servo_params(reach, c.motor_power)] * 3)
        self._servo_s = np.zeros((3, servo.SERVO_STATE))
        self._spin = servo.SPIN_DAMPING * surface.roughness
        self._ticks = servo.ticks(self.control_period, self.substeps)

    def _reset_physics(self) -> None:
        super()._reset_physics()
        servo.reset_state(self._servo_s)

    def _advance(self, motors: np.ndarray) -> None:
        d, m = self.data, self.model
        per_tick = self.substeps // self._ticks
        xfrc = d.xfrc_applied[self.body_id]
        xpos, xquat, xmat, qvel = self.body_views
        for _ in range(self._ticks):
            _servo_tick(self._servo_p, self._servo_s, motors, d.qpos, self._qadr, d.time,
                        d.ctrl, xmat, qvel, self._spin, xfrc)
            mujoco.mj_step(m, d, nstep=per_tick)


@numba.njit(cache=True)
def _robot_contact(geom, robot_geom, i):
    """(the robot geom, the other geom) of contact i, or (-1, -1) if the robot has none."""
    g1, g2 = geom[i, 0], geom[i, 1]
    if robot_geom[g2] >= 0:
        return g2, g1
    if robot_geom[g1] >= 0:
        return g1, g2
    return -1, -1


@numba.njit(cache=True)
def _point_velocity(out, sign, b, p, cvel, subtree_com, rootid):
    """out += sign * the world velocity of body b's point p (MuJoCo's com-based cvel)."""
    if b == 0:
        return
    c = subtree_com[rootid[b]]
    dx, dy, dz = p[0] - c[0], p[1] - c[1], p[2] - c[2]
    w = cvel[b]
    out[0] += sign * (w[3] + w[1] * dz - w[2] * dy)
    out[1] += sign * (w[4] + w[2] * dx - w[0] * dz)
    out[2] += sign * (w[5] + w[0] * dy - w[1] * dx)


@numba.njit(cache=True)
def _ode_friction(geom, pos, frame, robot_geom, mu_slip, geom_body, cvel, subtree_com,
                  rootid, xipos, xfrc, normal, scratch):
    """ODE's friction (surfaces.friction_force) at every contact of a robot geom, put on its
    body as a force and torque (xfrc). The normal force of a contact is the one MuJoCo found
    for it in the previous physics step (normal[robot geom, other geom, k], k: the order
    among the contacts of that pair: _normal_forces)."""
    xfrc[:, :] = 0.0
    count = np.zeros(normal.shape[:2], dtype=np.int64)
    v, f, t1, t2 = scratch[0:3], scratch[3:6], scratch[6:9], scratch[9:12]
    for i in range(geom.shape[0]):
        g, other = _robot_contact(geom, robot_geom, i)
        if g < 0:
            continue
        r = robot_geom[g]
        k = count[r, other]
        count[r, other] = k + 1
        if k >= normal.shape[2]:
            continue
        v[:] = 0.0
        _point_velocity(v, 1.0, geom_body[g], pos[i], cvel, subtree_com, rootid)
        _point_velocity(v, -1.0, geom_body[other], pos[i], cvel, subtree_com, rootid)
        friction_force(v, frame[i, 0:3], normal[r, other, k], mu_slip[r, 0], mu_slip[r, 1],
                       f, t1, t2)
        b = geom_body[g]
        dx, dy, dz = pos[i, 0] - xipos[b, 0], pos[i, 1] - xipos[b, 1], pos[i, 2] - xipos[b, 2]
        xfrc[b, 0] += f[0]
        xfrc[b, 1] += f[1]
        xfrc[b, 2] += f[2]
        xfrc[b, 3] += dy * f[2] - dz * f[1]
        xfrc[b, 4] += dz * f[0] - dx * f[2]
        xfrc[b, 5] += dx * f[1] - dy * f[0]


@numba.njit(cache=True)
def _normal_forces(geom, efc_address, efc_force, robot_geom, normal):
    """normal[robot geom, other geom, k] = MuJoCo's normal force of this step's contacts
    (condim 1: a contact's one constraint row)."""
    normal[:, :, :] = 0.0
    count = np.zeros(normal.shape[:2], dtype=np.int64)
    for i in range(geom.shape[0]):
        g, other = _robot_contact(geom, robot_geom, i)
        if g < 0:
            continue
        r = robot_geom[g]
        k = count[r, other]
        count[r, other] = k + 1
        if k < normal.shape[2]:
            normal[r, other, k] = efc_force[efc_address[i]]


class MujocoTwoWheeled(TwoWheeledRobot, MujocoRobot):
    """The body's and the wheels' contacts carry MuJoCo's normal force only (condim 1 in
    the model); their friction is ODE's law (surfaces.friction_force) with LpzRobots'
    surfaces, computed by our code at every physics step from the normal forces of the
    step before. (MuJoCo's own soft friction on the dragging capsule makes the robot hop
    and shifts its load onto the body: docs/physics.md.)"""

    model_file = "twowheeled.xml"
    ctrl_scale = 12.0  # rad/s at |y| = 1
    # the robot's geoms and their surfaces (nimm2.cpp: a plastic body, rubber 40 wheels)
    SURFACES = {"body": plastic(0.8), "wheel_left": rubber(40.0), "wheel_right": rubber(40.0)}

    def _configure(self, model: mujoco.MjModel) -> None:
        self._wheel_dofs = np.array([model.joint(j).dofadr[0]
                                     for j in ("wheel_left", "wheel_right")])
        self._robot_geom = np.full(model.ngeom, -1, dtype=np.int64)
        self._mu_slip = np.zeros((len(self.SURFACES), 2))
        for r, (name, surface) in enumerate(self.SURFACES.items()):
            self._robot_geom[model.geom(name).id] = r
            self._mu_slip[r] = friction(surface, FLOOR)  # (walls, obstacles: FLOOR too)
        self._geom_body = model.geom_bodyid.astype(np.int64)
        self._rootid = model.body_rootid.astype(np.int64)
        self._normal = np.zeros((len(self.SURFACES), model.ngeom, 4))
        self._scratch = np.zeros(12)

    def _reset_physics(self) -> None:
        super()._reset_physics()
        self._normal[:] = 0.0

    def _advance(self, motors: np.ndarray) -> None:
        m, d = self.model, self.data
        np.multiply(motors, self.ctrl_scale, out=d.ctrl)
        for _ in range(self.substeps):
            mujoco.mj_step1(m, d)  # positions, contacts, velocities
            c = d.contact
            _ode_friction(c.geom, c.pos, c.frame, self._robot_geom, self._mu_slip,
                          self._geom_body, d.cvel, d.subtree_com, self._rootid, d.xipos,
                          d.xfrc_applied, self._normal, self._scratch)
            mujoco.mj_step2(m, d)  # forces, constraint solution, integration
            _normal_forces(c.geom, c.efc_address, d.efc_force, self._robot_geom, self._normal)

    def wheel_speeds(self) -> np.ndarray:
        return self.data.qvel[self._wheel_dofs]


BODIES = {"spherical": MujocoSpherical, "twowheeled": MujocoTwoWheeled}  # (by robot name)
__all__ = ["MujocoRobot", "MujocoSpherical", "MujocoTwoWheeled", "BODIES", "arena_xml"]
