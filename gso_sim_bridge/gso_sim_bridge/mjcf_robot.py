"""Any MJCF model as a robot (`robot: mjcf`, `model: PATH`; no ROS import).

What the controller sees of it, by default:
- motor i: the model's actuator i. Each y_i in [-1, 1] is a target position in its joint's
  range, reached by a PD servo on that actuator (as LpzRobots' servos do): a position
  actuator is used as it is (its own gain); a motor (torque) actuator becomes a servo
  whose force limit is what the motor could give (gear x ctrlrange), full force at a
  quarter of the joint's range off target, damped critically for the joint's inertia at
  the start pose. The model is stepped with MuJoCo's implicitfast integrator, which
  takes the servos' damping implicitly (stable at the model's own time step).
- sensor i: the actuated joint i's position, scaled to [-1, 1] by its range, plus the
  bridge's coloured sensor noise.
- odometry: the body of the first free joint, or else the first body under the world
  (a planar model such as HalfCheetah: its slide and hinge root joints).
A model that cannot serve is one ValueError naming the file and why: it does not load,
it has no actuator, an actuator drives something other than a hinge or slide joint, a
driven joint has no range. n_sensors and n_motors come from the model.

`model` is a file path, or `PACKAGE:PATH` inside an installed Python package (the
Gymnasium bodies: `gymnasium:envs/mujoco/assets/ant.xml`, read from the installed wheel,
never copied here)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import mujoco
import numpy as np

from .mujoco_robots import MujocoRobot
from .robots import BodyViews, RobotConfig

_HINGE, _SLIDE = int(mujoco.mjtJoint.mjJNT_HINGE), int(mujoco.mjtJoint.mjJNT_SLIDE)
_FREE = int(mujoco.mjtJoint.mjJNT_FREE)
_JOINT_TRN = int(mujoco.mjtTrn.mjTRN_JOINT)
_AFFINE = int(mujoco.mjtBias.mjBIAS_AFFINE)


def model_path(model: str) -> Path:
    """The file `model` names: a path, or PACKAGE:PATH in an installed package."""
    if not model:
        raise ValueError("robot mjcf needs a model (a path to an MJCF file, or "
                         "PACKAGE:PATH inside an installed Python package)")
    path = Path(model).expanduser()
    if not path.exists() and ":" in model and not model.startswith("/"):
        package, inner = model.split(":", 1)
        spec = importlib.util.find_spec(package) if package.isidentifier() else None
        if spec is None or not spec.submodule_search_locations:
            raise ValueError(f"model {model}: no installed Python package '{package}'")
        path = Path(list(spec.submodule_search_locations)[0]) / inner
    if not path.is_file():
        raise ValueError(f"model {model}: no such file")
    return path


class MjcfRobot(MujocoRobot):
    kind = "mjcf"
    measures = ()

    def __init__(self, config: RobotConfig):
        self.path = model_path(config.model)
        if config.arena.kind != "none":
            raise ValueError(f"robot mjcf: arena '{config.arena.kind}' is not built into a "
                             "model of your own (arena none; add walls to the MJCF file)")
        try:
            self.model = mujoco.MjModel.from_xml_path(str(self.path))
        except Exception as exc:  # noqa: BLE001 - mujoco's own error: parse, include, mesh
            raise ValueError(f"{self.path}: cannot load the model: "
                             f"{' '.join(str(exc).split())}") from None
        self._servos(self.model)
        super().__init__(config)

    def _servos(self, m: mujoco.MjModel) -> None:
        if m.nu == 0:
            raise ValueError(f"{self.path}: the model has no actuator (motor) to drive")
        joints = []
        for i in range(m.nu):
            name = m.actuator(i).name or f"actuator{i}"
            j = int(m.actuator_trnid[i, 0])
            if int(m.actuator_trntype[i]) != _JOINT_TRN or int(m.jnt_type[j]) not in (
                    _HINGE, _SLIDE):
                raise ValueError(f"{self.path}: actuator {name} does not drive a hinge or "
                                 "slide joint (tendons, sites, free joints: not supported)")
            if not m.jnt_limited[j] or not m.jnt_range[j, 1] > m.jnt_range[j, 0]:
                raise ValueError(f"{self.path}: joint {m.joint(j).name or j} of actuator "
                                 f"{name} has no range (limited=\"true\" range=\"lo hi\"): a "
                                 "motor value cannot be mapped to a target in it")
            joints.append(j)
        self._joints = np.array(joints)
        self.motor_names = tuple(m.actuator(i).name or m.joint(j).name or f"y{i}"
                                 for i, j in enumerate(joints))
        self.sensor_names = tuple(f"{m.joint(j).name or f'joint{j}'}_pos" for j in joints)

    def _build(self) -> None:
        m = self.model
        self._set_steps(m)
        m.opt.integrator = int(mujoco.mjtIntegrator.mjINT_IMPLICITFAST)
        self.data = d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        lo, hi = m.jnt_range[self._joints, 0], m.jnt_range[self._joints, 1]
        self._mid, self._half = (lo + hi) / 2, (hi - lo) / 2
        self._qadr = m.jnt_qposadr[self._joints]
        gear = m.actuator_gear[:, 0].copy()
        # a position actuator's target is in its length units (gear x angle); a motor made
        # a servo here works in joint units (gear 1)
        self._gear = gear.copy()
        for i, j in enumerate(self._joints):
            if int(m.actuator_biastype[i]) == _AFFINE and m.actuator_biasprm[i, 1] < 0:
                continue  # a position actuator: its own servo
            force = gear[i] * max(abs(m.actuator_ctrlrange[i, 0]), abs(m.actuator_ctrlrange[i, 1]))
            if not m.actuator_ctrllimited[i] or not force > 0:
                force = gear[i] * 1.0
            kp = force / (0.25 * (hi[i] - lo[i]))  # full force a quarter range off target
            inertia = float(m.dof_M0[m.jnt_dofadr[j]])  # (diagonal, at the start pose)
            kv = 2.0 * math.sqrt(kp * max(inertia, 1e-6))  # critical, at the start pose
            m.actuator_gear[i, 0] = self._gear[i] = 1.0  # (force = torque)
            m.actuator_gaintype[i] = int(mujoco.mjtGain.mjGAIN_FIXED)
            m.actuator_gainprm[i, :3] = (kp, 0.0, 0.0)
            m.actuator_biastype[i] = _AFFINE
            m.actuator_biasprm[i, :3] = (0.0, -kp, -kv)
            m.actuator_forcelimited[i] = 1
            m.actuator_forcerange[i] = (-force, force)
            m.actuator_ctrllimited[i] = 1
            m.actuator_ctrlrange[i] = (lo[i], hi[i])
        free = [j for j in range(m.njnt) if int(m.jnt_type[j]) == _FREE]
        self.body_id = int(m.jnt_bodyid[free[0]]) if free else next(
            b for b in range(1, m.nbody) if int(m.body_parentid[b]) == 0)
        self._free_dof = int(m.jnt_dofadr[free[0]]) if free else -1
        self._vel = d.qvel[self._free_dof:self._free_dof + 6] if free else np.zeros(6)
        self._ang = np.zeros(6)
        b = self.body_id
        self.body_views = BodyViews(d.xpos[b], d.xquat[b], d.xmat[b], self._vel)

    def _reset_physics(self) -> None:
        super()._reset_physics()
        self._body_velocity()

    def _advance(self, motors: np.ndarray) -> None:
        np.multiply(self._gear, self._mid + motors * self._half, out=self.data.ctrl)
        mujoco.mj_step(self.model, self.data, nstep=self.substeps)
        self._body_velocity()

    def _body_velocity(self) -> None:
        """A model without a free joint: the body's velocity as a free joint's qvel reads
        (linear in the world, angular in the body frame), into the odometry's view."""
        if self._free_dof >= 0:
            return
        mujoco.mj_objectVelocity(self.model, self.data, int(mujoco.mjtObj.mjOBJ_BODY),
                                 self.body_id, self._ang, 1)  # (rotation, linear), local
        rot = self.data.xmat[self.body_id].reshape(3, 3)
        self._vel[:3] = rot @ self._ang[3:]
        self._vel[3:] = self._ang[:3]

    def clean_sensors(self) -> np.ndarray:
        return (self.data.qpos[self._qadr] - self._mid) / self._half
