"""`ros2 run gso_controller teacher`: one node for every teacher of `teachers.TEACHERS`.

The teacher is the parameter `kind` (the params file's `teacher` section says which,
with that teacher's own parameters); kind `none` (a scenario without a teacher) says so
and ends (exit 0). The node subscribes to what the teacher listens to, builds the
step's input exactly as the in-process runner does (`teachers.StepInput`), and
publishes what it produces, stamped for the step that consumes it (the contract's
stamp rule):
- sensors / odom listeners answer the message of step t with stamp t;
- motors listeners (cross-motor) answer step t with y(t-1): in lock-step the sensor
  stream says which step follows which (the answer to the reading before t carries
  that reading's stamp), so no period is assumed; a first step (no reading before it,
  or time went back: a reset) gets "nothing to teach" (an empty message). In real time
  each y is answered when it arrives, stamped with the newest reading seen.
"""

from __future__ import annotations

from collections import OrderedDict

from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState

import gso_msgs_py as contract
from gso_msgs_py.diagnostics import OK, WARN, publish_status
from gso_msgs_py.node_main import run
from gso_msgs_py.node_params import NothingToRun, StartupError, check_overrides, declare

from . import teachers
from .teachers import StepInput

TOPICS = {"motor_target": contract.MOTOR_TARGET, "sensor_target": contract.SENSOR_TARGET,
          "reward": contract.REWARD}
NAMES = {"motor_target": "y", "sensor_target": "x", "reward": "reward"}
KEEP_MOTORS = 64  # answers y(t) kept for the lock-step pairing (a few steps suffice)


class TeacherNode(Node):
    """The shell: parameters, subscriptions by what the teacher listens to, the
    teaching publisher, bad-input counting, /diagnostics."""

    def __init__(self, strict_params: bool = True, **kwargs):
        super().__init__("teacher", **kwargs)
        given = getattr(self, "_parameter_overrides", {})
        kind = given["kind"].value if "kind" in given else teachers.KIND.default
        try:
            table = teachers.node_params(kind)
        except ValueError as exc:
            raise StartupError(f"parameter {exc}") from None
        if kind == teachers.NONE:
            self.destroy_node()
            raise NothingToRun("teacher kind none: this scenario has nothing to teach")
        cls = teachers.TEACHERS[kind]
        self.kind = kind
        # a change is validated by building the teacher from it, applied by keeping it
        self.cfg = declare(self, table, validate=lambda cfg, changes: cls(cfg),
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
        # motors listeners: the stamp of the reading before the newest (None: none yet),
        # the answers y(s) by stamp s, and the steps waiting for theirs {s: t}
        self._newest_stamp: int | None = None
        self._motors: OrderedDict[int, object] = OrderedDict()
        self._waiting: dict[int, int] = {}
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
            return self._next_step(stamp)
        try:
            x = self._vector(msg, "sensor message")
        except contract.BadMessage as exc:
            return self._reject(exc)
        self._answer(StepInput(stamp_ns=stamp, sensors=x))

    def _next_step(self, stamp: int) -> None:
        """A motors listener sees step `stamp` begin: its y(t-1) is the answer to the
        reading before it."""
        before, self._newest_stamp = self._newest_stamp, stamp
        if before is not None and stamp == before:
            return  # the bridge asked again: that step is answered or waiting already
        if before is None or stamp < before:  # a first step, or a reset
            self._motors.clear()
            self._waiting.clear()
            return self._publish(None, stamp)
        if self.mode != "lockstep":
            return  # real time: every y is answered as it arrives
        y = self._motors.pop(before, None)
        if y is None:
            self._waiting[before] = stamp
            while len(self._waiting) > KEEP_MOTORS:
                self._waiting.pop(next(iter(self._waiting)))
        else:
            self._answer(StepInput(stamp_ns=stamp, previous_motors=y))

    def _on_motors(self, msg: JointState) -> None:
        try:
            y = self._vector(msg, "motor message")
        except contract.BadMessage as exc:
            return self._reject(exc)
        stamp = contract.stamp_ns(msg.header.stamp)
        if self.mode != "lockstep":
            newest = self._newest_stamp if self._newest_stamp is not None else stamp
            return self._answer(StepInput(stamp_ns=max(newest, stamp),
                                          previous_motors=y))
        step = self._waiting.pop(stamp, None)
        if step is not None:
            return self._answer(StepInput(stamp_ns=step, previous_motors=y))
        self._motors[stamp] = y
        while len(self._motors) > KEEP_MOTORS:
            self._motors.popitem(last=False)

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
        publish_status(self, self.pub_diag, self.get_name(), self.kind,
                       WARN if self.rejected else OK,
                       "rejected inputs" if self.rejected else "running",
                       {"published": self.published, "rejected_messages": self.rejected})


def main(args=None):
    run(TeacherNode, args)
