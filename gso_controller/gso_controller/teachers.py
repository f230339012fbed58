"""Teachers: one object per kind of guidance (no ROS import).

A teacher says what it listens to, what it produces, which parameters it has
(with their specs), and turns the inputs of one control step into the teaching
for that step. The generic ROS shell (`teacher_nodes.py`) and the in-process
runner call the same object with the same inputs - the same stamp, the same
arrays - so a lock-step run and an in-process run are identical bit for bit.

    teacher = TEACHERS["motor_teacher"]({"pattern": "sine", "period": 4.0})
    value = teacher.teach(StepInput(stamp_ns=k * period_ns, sensors=x))
    apply_teaching(ctl, teacher.produces, value)
    y = ctl.step(x)  # ctl.last_motor_target: the motor target this step used

Adding a teacher: a subclass registered with `@register` (here or in a module
imported by the package) and a params file whose `teacher` section names it
(`kind: <its kind>`). Nothing else knows teachers by name: the one teacher node, the
launch file, the runner and the figures take whatever the params file says.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, ClassVar, NamedTuple

import numpy as np

from gso_msgs_py.spec import MODES, NS_PER_S, Param, ParamSpec

from .guidance import (
    PATTERNS,
    REWARDS,
    CrossMotorTeaching,
    MotorPattern,
    RewardFunction,
    SensorTargetRule,
)

if TYPE_CHECKING:  # (a teacher node does not load the controller's compiled kernel)
    from .homeokinesis import Controller

PRODUCES = ("motor_target", "sensor_target", "reward")
LISTENS = ("sensors", "motors", "odom")


class Odometry(NamedTuple):
    """The body's pose and twist as the bridge publishes them (nav_msgs/Odometry).
    (Named tuples: immutable, and built at every step of a run without cost.)"""

    quaternion_wxyz: tuple[float, float, float, float]
    linear_body: tuple[float, float, float]
    angular_body: tuple[float, float, float]


class StepInput(NamedTuple):
    """What a teacher may use for control step k.

    stamp_ns: the step's time (the stamp of the sensor reading x_k), ns;
    sensors: x_k (n,); previous_motors: y_(k-1) (m,), None at the first step;
    odometry: the robot's ground truth at step k."""

    stamp_ns: int
    sensors: np.ndarray | None = None
    previous_motors: np.ndarray | None = None
    odometry: Odometry | None = None

    @property
    def time_s(self) -> float:
        """The step's time in seconds, computed one way for the node and the runner."""
        return self.stamp_ns / NS_PER_S


TEACHERS: dict[str, type[Teacher]] = {}


def register(cls: type[Teacher]) -> type[Teacher]:
    if cls.kind in TEACHERS:
        raise ValueError(f"teacher {cls.kind!r} registered twice")
    if cls.listens not in LISTENS or cls.produces not in PRODUCES:
        raise ValueError(f"teacher {cls.kind!r}: listens one of {LISTENS}, produces one "
                         f"of {PRODUCES}")
    TEACHERS[cls.kind] = cls
    return cls


class Teacher:
    """Base: parameters from `params` (missing keys: their defaults), validated."""

    kind: ClassVar[str] = ""
    listens: ClassVar[str] = "sensors"
    produces: ClassVar[str] = "motor_target"
    params: ClassVar[tuple[ParamSpec, ...]] = ()

    def __init__(self, cfg: dict | None = None):
        cfg = dict(cfg or {})
        self.cfg = {p.name: cfg.get(p.name, p.default) for p in self.params}
        for p in self.params:
            p.check(self.cfg[p.name])

    def teach(self, inp: StepInput):
        """The teaching for this step (array for targets, float for a reward), or None:
        nothing to teach at this step."""
        raise NotImplementedError


@register
class MotorTeacher(Teacher):
    """Motor target pattern over (sim) time (paper Fig. 4): constant, sine, square, or
    a schedule (sine, then square from switch_time)."""

    kind = "motor_teacher"
    listens = "sensors"
    produces = "motor_target"
    params = (
        ParamSpec("pattern", "sine", None, None, "constant | sine | square | schedule (sine, "
                  "then square from switch_time)", choices=PATTERNS),
        ParamSpec("amplitude", 0.8, 0.0, 1.0, "amplitude of the target, in motor units"),
        ParamSpec("period", 4.0, 1e-3, 1e6, "period of sine / square, s"),
        ParamSpec("phases", [0.0], None, None, "per-motor phase, rad (missing motors: 0)"),
        ParamSpec("switch_time", 300.0, 0.0, 1e9, "schedule: sine before, square from this "
                  "time, s"),
        ParamSpec("n_motors", 0, 0, 1000, "motors to teach; 0: as many as sensors"),
    )

    def __init__(self, cfg=None):
        super().__init__(cfg)
        c = self.cfg
        self.pattern = MotorPattern(c["pattern"], float(c["amplitude"]), float(c["period"]),
                                    tuple(float(p) for p in c["phases"]),
                                    float(c["switch_time"]))

    def teach(self, inp: StepInput) -> np.ndarray:
        m = self.cfg["n_motors"] or (0 if inp.sensors is None else len(inp.sensors))
        if m == 0:
            raise ValueError("motor teacher: n_motors is 0 and the sensor message is empty")
        return self.pattern.target(inp.time_s, m)


@register
class SensorTeacher(Teacher):
    """Distal teaching: a sensor target from the current sensors, one rule per
    component (a number fixes it, 'keep' keeps the current value)."""

    kind = "sensor_teacher"
    listens = "sensors"
    produces = "sensor_target"
    params = (ParamSpec("rule", ["0", "keep", "keep"], None, None,
                        "per sensor: a number, or 'keep' (paper, SPHERICAL: ['0', 'keep', "
                        "'keep'])"),)

    def __init__(self, cfg=None):
        super().__init__(cfg)
        self.rule = SensorTargetRule.parse(self.cfg["rule"])

    def teach(self, inp: StepInput) -> np.ndarray:
        return self.rule.target(inp.sensors)


@register
class CrossMotorTeacher(Teacher):
    """Cross-motor teaching: the controller's previous outputs, permuted. At the first
    step there is no previous output: nothing to teach. (The node pairs y(t-1) with
    step t by the stamps of the sensor stream: no period of its own.)"""

    kind = "cross_motor_teacher"
    listens = "motors"
    produces = "motor_target"
    params = (
        ParamSpec("permutation", [1, 0], None, None, "source motor of each motor, 0-based "
                  "(paper: [1, 0])"),
        ParamSpec("signs", [1.0, 1.0], None, None, "sign per motor: 1 symmetry, -1 "
                  "anti-symmetry"),
        ParamSpec("threshold", 0.0, 0.0, 1.0, "a source weaker than this teaches the motor "
                  "its own value"),
    )

    def __init__(self, cfg=None):
        super().__init__(cfg)
        c = self.cfg
        self.rule = CrossMotorTeaching(tuple(c["permutation"]), tuple(c["signs"]),
                                       float(c["threshold"]))

    @property
    def n_motors(self) -> int:
        return len(self.rule.permutation)

    def teach(self, inp: StepInput) -> np.ndarray | None:
        if inp.previous_motors is None:
            return None
        return self.rule.target(inp.previous_motors)


@register
class RewardTeacher(Teacher):
    """Reward from the odometry, as in Martius, Herrmann & Der 2007 (see
    guidance.RewardFunction): speed or spin."""

    kind = "reward_teacher"
    listens = "odom"
    produces = "reward"
    params = (
        ParamSpec("reward", "speed", None, None, "speed: r = tanh(|v|/speed_reference - 1); "
                  "spin: r = |w_z|/spin_reference - 1 (w_z about the world vertical); axis: "
                  "+1 while `axis` is the major rotation axis, else -1. r = 0 "
                  "is neutral; the controller's update is scaled by clip(1 - gamma tanh r, "
                  "0.01, 2)", choices=REWARDS),
        ParamSpec("speed_reference", 4.0, 1e-3, 1e3, "speed reward: the neutral speed, m/s "
                  "(2007: 4); slower is punished, faster rewarded"),
        ParamSpec("spin_reference", 3.0, 1e-3, 1e3, "spin reward: the neutral turning rate, "
                  "rad/s (2007: 3)"),
        ParamSpec("scale", 1.0, -1e3, 1e3, "r is multiplied by this (-1: punish instead)"),
        ParamSpec("axis", 1, 1, 3, "axis reward: the body axis whose rolling is rewarded "
                  "(r = +1 while it is the major axis of rotation, -1 otherwise)"),
    )

    def __init__(self, cfg=None):
        super().__init__(cfg)
        c = self.cfg
        self.reward = RewardFunction(c["reward"], float(c["speed_reference"]),
                                     float(c["spin_reference"]), float(c["scale"]),
                                     int(c["axis"]))

    def teach(self, inp: StepInput) -> float:
        o = inp.odometry
        return self.reward.reward_from_odometry(o.quaternion_wxyz, o.linear_body,
                                                o.angular_body)


# --- the teacher node's parameters (ROS-free: params files are checked against them) ------

NONE = "none"  # a scenario without a teacher
MODE = Param("mode", "realtime", "QoS of the sensor/motor streams: realtime | lockstep",
             choices=MODES, read_only=True)
KIND = Param("kind", NONE, "the teacher: " + ", ".join(TEACHERS) + "; none: nothing to "
             "teach (the node says so and ends)", read_only=True,
             choices=(NONE, *TEACHERS))


def node_params(kind: str = NONE) -> tuple[ParamSpec, ...]:
    """The teacher node's parameters: the kind, the mode, then that teacher's own specs
    (ValueError for a kind that is not registered)."""
    if kind == NONE:
        return (KIND, MODE)
    return (KIND, MODE, *teacher_class(kind).params)


def teacher_class(kind: str) -> type[Teacher]:
    if kind not in TEACHERS:
        raise ValueError(f"teacher kind must be {NONE} or one of {', '.join(TEACHERS)}, "
                         f"got {kind!r}")
    return TEACHERS[kind]


def teaching_setter(ctl: Controller, produces: str):
    """The controller's method that takes this kind of teaching (bound once: the runner
    calls it at every step)."""
    setters = {"motor_target": ctl.set_motor_teaching, "sensor_target": ctl.set_sensor_teaching,
               "reward": ctl.set_reward}
    if produces not in setters:
        raise ValueError(f"teaching must be one of {PRODUCES}, got {produces!r}")
    return setters[produces]


def apply_teaching(ctl: Controller, produces: str, value) -> None:
    """Give the controller one step's teaching (the motor target the step then used:
    `ctl.last_motor_target`). Raises ValueError for a bad value."""
    teaching_setter(ctl, produces)(value)


def make_teacher(kind: str, cfg: dict | None = None) -> Teacher | None:
    """The teacher of this kind with these parameters (None for kind none)."""
    if kind == NONE:
        return None
    return teacher_class(kind)(cfg)
