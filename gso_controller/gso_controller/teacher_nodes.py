"""Teacher nodes: each publishes one kind of teaching that the controller
blends in with gamma. Thin shells over the pieces in `guidance.py`.

Every teaching message is stamped for the step that consumes it (the
contract's stamp rule): the motor, sensor and reward teachers answer the
sensor / odometry message of step t with stamp t; the cross-motor teacher
answers the motor command of step t-1 with stamp (t-1) + control_period.
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

import gso_msgs_py as contract
from gso_msgs_py.node_main import run
from gso_msgs_py.node_params import Param, declare

from .guidance import PATTERNS, REWARDS, teacher_piece

MODE = Param("mode", "realtime", "QoS of the sensor/motor streams: realtime | lockstep",
             choices=contract.MODES, read_only=True)


class TeacherNode(Node):
    """Shared shell: parameters, the teaching publisher, bad-input counting."""

    kind = ""  # the teacher's name in guidance.TEACHERS (and its default node name)
    topic = ""
    params: tuple[Param, ...] = ()

    def __init__(self, name: str, **kwargs):
        super().__init__(name, **kwargs)
        # a change is validated by building the piece from it, applied by keeping that piece
        self.cfg = declare(self, (MODE, *self.params),
                           validate=lambda cfg, changes: self.build(cfg),
                           apply=lambda changes: setattr(self, "piece", self.build(self.cfg)))
        self.piece = self.build(self.cfg)
        self.qos = contract.stream_qos(self.cfg["mode"])
        self.pub = self.create_publisher(JointState, self.topic, contract.TEACHING_QOS)
        self.rejected = 0
        self.published = 0
        self.throttled = contract.Throttled(self.get_logger())
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    def build(self, cfg: dict):
        """The core piece from the parameters."""
        return teacher_piece(self.kind, cfg)

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(name=self.get_name(), hardware_id=self.kind)
        status.level = DiagnosticStatus.WARN if self.rejected else DiagnosticStatus.OK
        status.message = "rejected inputs" if self.rejected else "running"
        status.values = [KeyValue(key="published", value=str(self.published)),
                         KeyValue(key="rejected_messages", value=str(self.rejected))]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)

    def reject(self, exc: Exception) -> None:
        self.rejected += 1
        self.throttled.warning("input", f"dropped: {exc}")

    def publish(self, values, names, stamp_ns: int) -> None:
        self.pub.publish(contract.vector_msg(values, names, stamp_ns))
        self.published += 1


class MotorTeacher(TeacherNode):
    """Motor target pattern over (sim) time, answered to each sensor message."""

    kind = "motor_teacher"
    topic = contract.MOTOR_TARGET
    params = (
        Param("pattern", "sine", "constant | sine | square | schedule (sine, then square "
              "from switch_time)", choices=PATTERNS),
        Param("amplitude", 0.8, "amplitude of the target, in motor units", 0.0, 1.0),
        Param("period", 4.0, "period of sine / square, s", 1e-3, 1e6),
        Param("phases", [0.0], "per-motor phase, rad (missing motors: 0)"),
        Param("switch_time", 300.0, "schedule: sine before, square from this time, s",
              0.0, 1e9),
        Param("n_motors", 0, "motors to teach; 0: as many as sensors", 0, 1000),
    )

    def __init__(self, **kwargs):
        super().__init__(self.kind, **kwargs)
        self.create_subscription(JointState, contract.SENSORS, self._on_sensors, self.qos)

    def _on_sensors(self, msg: JointState) -> None:
        stamp = contract.stamp_ns(msg.header.stamp)
        m = self.cfg["n_motors"] or len(msg.position)
        if m == 0:
            return self.reject(ValueError("sensor message without values"))
        target = self.piece.target(stamp / contract.NS_PER_S, m)
        self.publish(target, [f"y{i}" for i in range(m)], stamp)


class SensorTeacher(TeacherNode):
    """Distal teaching: a sensor target from the current sensors by a rule per
    component (a number fixes it, 'keep' keeps the current value)."""

    kind = "sensor_teacher"
    topic = contract.SENSOR_TARGET
    params = (Param("rule", ["0", "keep", "keep"], "per sensor: a number, or 'keep' "
                    "(paper, SPHERICAL: ['0', 'keep', 'keep'])"),)

    def __init__(self, **kwargs):
        super().__init__(self.kind, **kwargs)
        self.create_subscription(JointState, contract.SENSORS, self._on_sensors, self.qos)

    def _on_sensors(self, msg: JointState) -> None:
        try:
            x = contract.vector_from_msg(msg, len(self.piece.components), "sensor message")
        except contract.BadMessage as exc:
            return self.reject(exc)
        self.publish(self.piece.target(x), list(msg.name),
                     contract.stamp_ns(msg.header.stamp))


class CrossMotorTeacher(TeacherNode):
    """Cross-motor teaching: the controller's previous outputs, permuted.

    The teaching of step t comes from y(t-1). At the first step (a reading stamped
    within the first control period: a fresh or reset bridge) there is no y(t-1):
    the teacher says so with an empty teaching message, and a lock-step controller
    does not wait for it."""

    kind = "cross_motor_teacher"
    topic = contract.MOTOR_TARGET
    params = (
        Param("permutation", [1, 0], "source motor of each motor, 0-based (paper: [1, 0])"),
        Param("signs", [1.0, 1.0], "sign per motor: 1 symmetry, -1 anti-symmetry"),
        Param("threshold", 0.0, "a source weaker than this teaches the motor its own value",
              0.0, 1.0),
        Param("control_period", 0.01, "s; the target of y(t-1) is stamped t-1 + this",
              1e-4, 1.0),
    )

    def __init__(self, **kwargs):
        super().__init__(self.kind, **kwargs)
        self.create_subscription(JointState, contract.MOTORS, self._on_motors, self.qos)
        self.create_subscription(JointState, contract.SENSORS, self._on_sensors, self.qos)

    def _on_sensors(self, msg: JointState) -> None:
        stamp = contract.stamp_ns(msg.header.stamp)
        if stamp < round(self.cfg["control_period"] * contract.NS_PER_S):
            self.publish([], [], stamp)  # nothing to teach at the first step

    def _on_motors(self, msg: JointState) -> None:
        try:
            y = contract.vector_from_msg(msg, len(self.piece.permutation), "motor message")
        except contract.BadMessage as exc:
            return self.reject(exc)
        stamp = contract.stamp_ns(msg.header.stamp) + round(
            self.cfg["control_period"] * contract.NS_PER_S)
        self.publish(self.piece.target(y), list(msg.name), stamp)


class RewardTeacher(TeacherNode):
    """Reward from the odometry: speed or rotation about the vertical axis."""

    kind = "reward_teacher"
    topic = contract.REWARD
    params = (
        Param("kind", "speed", "speed | rotation | neg_speed | neg_rotation", choices=REWARDS),
        Param("scale", 1.0, "reward = scale * measure", -1e3, 1e3),
    )

    def __init__(self, **kwargs):
        super().__init__(self.kind, **kwargs)
        self.create_subscription(Odometry, contract.ODOM, self._on_odom, self.qos)

    def _on_odom(self, msg: Odometry) -> None:
        q, tw = msg.pose.pose.orientation, msg.twist.twist  # twist: body frame (nav_msgs)
        try:
            r = self.piece.reward_from_odometry(
                (q.w, q.x, q.y, q.z), (tw.linear.x, tw.linear.y, tw.linear.z),
                (tw.angular.x, tw.angular.y, tw.angular.z))
        except ValueError as exc:
            return self.reject(exc)
        self.publish([r], ["reward"], contract.stamp_ns(msg.header.stamp))


TEACHER_NODES = (MotorTeacher, SensorTeacher, CrossMotorTeacher, RewardTeacher)


def motor_teacher_main(args=None):
    run(MotorTeacher, args)


def sensor_teacher_main(args=None):
    run(SensorTeacher, args)


def cross_motor_teacher_main(args=None):
    run(CrossMotorTeacher, args)


def reward_teacher_main(args=None):
    run(RewardTeacher, args)
