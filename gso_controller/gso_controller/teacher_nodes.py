"""Teacher nodes: one generic shell around any teacher of `teachers.TEACHERS`.

`ros2 run gso_controller teacher --ros-args -p kind:=<kind>` runs any registered
teacher; `motor_teacher`, `sensor_teacher`, `cross_motor_teacher` and
`reward_teacher` are the same shell with the kind fixed. The shell subscribes to
what the teacher listens to, builds the step's input exactly as the in-process
runner does (`teachers.StepInput`), and publishes what it produces, stamped for
the step that consumes it (the contract's stamp rule):
- sensors / odom listeners answer the message of step t with stamp t;
- motors listeners (cross-motor) answer y(t-1) with stamp (t-1) + control_period,
  and say "nothing to teach" (an empty message) for a first step, where there is
  no y(t-1).
"""

from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

import gso_msgs_py as contract
from gso_msgs_py.node_main import run
from gso_msgs_py.node_params import StartupError, check_overrides, declare

from . import teachers
from .teachers import StepInput

TOPICS = {"motor_target": contract.MOTOR_TARGET, "sensor_target": contract.SENSOR_TARGET,
          "reward": contract.REWARD}
NAMES = {"motor_target": "y", "sensor_target": "x", "reward": "reward"}
KIND, node_params = teachers.KIND, teachers.node_params


class TeacherNode(Node):
    """The shell: parameters, subscriptions by what the teacher listens to, the
    teaching publisher, bad-input counting, /diagnostics."""

    def __init__(self, kind: str | None = None, strict_params: bool = True, **kwargs):
        super().__init__(kind or "teacher", **kwargs)
        if kind is None:  # the generic executable: the kind is a parameter
            kind = declare(self, (KIND,))["kind"]
            if kind not in teachers.TEACHERS:
                raise StartupError(f"parameter kind must be one of "
                                   f"{', '.join(teachers.TEACHERS)}, got {kind!r}")
        cls = teachers.TEACHERS[kind]
        self.kind = kind
        # a change is validated by building the teacher from it, applied by keeping it
        self.cfg = declare(self, node_params(cls), validate=lambda cfg, changes: cls(cfg),
                           apply=lambda changes: setattr(self, "teacher", cls(self.cfg)))
        if strict_params:  # (see HomeokineticNode)
            check_overrides(self)
        self.teacher = cls(self.cfg)
        self.mode = self.cfg["mode"]
        qos = contract.stream_qos(self.mode)
        self.pub = self.create_publisher(JointState, TOPICS[cls.produces],
                                         contract.TEACHING_QOS)
        self.rejected = 0
        self.published = 0
        self.throttled = contract.Throttled(self.get_logger())
        if cls.listens == "odom":
            self.create_subscription(Odometry, contract.ODOM, self._on_odom, qos)
        else:
            self.create_subscription(JointState, contract.SENSORS, self._on_sensors, qos)
        if cls.listens == "motors":
            self.create_subscription(JointState, contract.MOTORS, self._on_motors, qos)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_timer(1.0, self._publish_diagnostics,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

    # ------------------------------------------------------------ inputs
    def _vector(self, msg: JointState, what: str):
        return contract.vector_from_msg(msg, len(msg.position), what)

    def _on_sensors(self, msg: JointState) -> None:
        stamp = contract.stamp_ns(msg.header.stamp)
        if self.teacher.listens == "motors":
            if stamp < self.teacher.period_ns:  # a first step: no y(t-1) will come
                self._publish(None, stamp)
            return
        try:
            x = self._vector(msg, "sensor message")
        except contract.BadMessage as exc:
            return self._reject(exc)
        self._answer(StepInput(stamp_ns=stamp, sensors=x))

    def _on_motors(self, msg: JointState) -> None:
        try:
            y = self._vector(msg, "motor message")
        except contract.BadMessage as exc:
            return self._reject(exc)
        stamp = contract.stamp_ns(msg.header.stamp) + self.teacher.period_ns
        self._answer(StepInput(stamp_ns=stamp, previous_motors=y))

    def _on_odom(self, msg: Odometry) -> None:
        q, tw = msg.pose.pose.orientation, msg.twist.twist  # twist: body frame (nav_msgs)
        odom = teachers.Odometry((q.w, q.x, q.y, q.z),
                                 (tw.linear.x, tw.linear.y, tw.linear.z),
                                 (tw.angular.x, tw.angular.y, tw.angular.z))
        self._answer(StepInput(stamp_ns=contract.stamp_ns(msg.header.stamp), odometry=odom))

    def _answer(self, inp: StepInput) -> None:
        try:
            value = self.teacher.teach(inp)
        except ValueError as exc:
            return self._reject(exc)
        self._publish(value, inp.stamp_ns)

    # ------------------------------------------------------------ outputs
    def _publish(self, value, stamp_ns: int) -> None:
        """value: array, float (a reward) or None (an empty message: nothing to teach)."""
        values = [] if value is None else [value] if isinstance(value, float) else value
        prefix = NAMES[self.teacher.produces]
        names = ["reward"] if prefix == "reward" and values else [
            f"{prefix}{i}" for i in range(len(values))]
        self.pub.publish(contract.vector_msg(values, names, stamp_ns))
        self.published += 1

    def _reject(self, exc: Exception) -> None:
        self.rejected += 1
        self.throttled.warning("input", f"dropped: {exc}")

    def _publish_diagnostics(self) -> None:
        status = DiagnosticStatus(name=self.get_name(), hardware_id=self.kind)
        status.level = DiagnosticStatus.WARN if self.rejected else DiagnosticStatus.OK
        status.message = "rejected inputs" if self.rejected else "running"
        status.values = [KeyValue(key="published", value=str(self.published)),
                         KeyValue(key="rejected_messages", value=str(self.rejected))]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)


def teacher_main(args=None):
    run(TeacherNode, args)


def _fixed(kind: str):
    def main(args=None):
        run(lambda: TeacherNode(kind), args)
    return main


motor_teacher_main = _fixed("motor_teacher")
sensor_teacher_main = _fixed("sensor_teacher")
cross_motor_teacher_main = _fixed("cross_motor_teacher")
reward_teacher_main = _fixed("reward_teacher")
