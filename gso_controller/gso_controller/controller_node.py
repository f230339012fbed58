"""`ros2 run gso_controller homeokinetic`: the homeokinetic controller node.

A thin shell around `homeokinesis.Homeokinetic`:
- realtime: a `rate_hz` timer on the node clock (follows /clock with
  use_sim_time) steps the core on the newest sensor reading;
- lockstep: each new sensor message is answered at once (optionally after
  waiting for the teaching stamped for it), with the same stamp.
Teaching arrives on `teaching/*`; gamma and the learning rates are runtime
parameters. Sensors stale for `sensor_timeout` (wall time): no learning, zero
motors, reported; resumes when they return. The learned state is saved to
`state_file` on shutdown, every `save_period` s and on `~/save`.
"""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

import gso_msgs_py as contract
from gso_msgs_py.node_main import run
from gso_msgs_py.node_params import Param, declare

from .homeokinesis import (
    PARAM_SPECS,
    Homeokinetic,
    HomeokineticParams,
    warm_up,
)

CORE_PARAMS = tuple(
    Param(s.name, s.default, s.description, s.low, s.high, read_only=not s.runtime)
    for s in PARAM_SPECS if s.name != "causeaware") + (
    Param("causeaware", -1.0, "model update uses y + causeaware*pinv(A) xi; -1: the "
          "default (0.01 with extended model, else 0)", -1.0, 1.0),)
NODE_PARAMS = (
    Param("mode", "realtime", "realtime (timer) | lockstep (answer each sensor message)",
          choices=contract.MODES, read_only=True),
    Param("rate_hz", 100.0, "realtime: control rate on the node clock, Hz", 1.0, 10000.0,
          read_only=True),
    Param("n_motors", 0, "number of motors; 0: as many as sensors", 0, 1000, read_only=True),
    Param("motor_names", [""], "names in the motor message ([''] : y0, y1, ...)",
          read_only=True),
    Param("sensor_timeout", 0.5, "wall s without sensors before learning stops and the "
          "motors are zeroed", 0.01, 3600.0),
    Param("teaching_timeout", 0.5, "realtime: teaching older than this (wall s) is not "
          "applied", 0.01, 3600.0),
    Param("wait_for_teaching", False, "lockstep: wait for the teaching stamped for each "
          "step (deterministic guided runs)", read_only=True),
    Param("teaching_wait", 1.0, "lockstep: longest wait for a step's teaching, wall s; "
          "after one expired wait the teacher counts as absent (no more waiting) until "
          "it publishes again", 0.0, 60.0),
    Param("guidance_start", 0.0, "sim time (s) from which gamma applies; before: gamma "
          "counts as 0", 0.0, 1e9),
    Param("state_file", "", "learned state: loaded at start if it exists, saved on "
          "shutdown, every save_period and on ~/save ('' : none)", read_only=True),
    Param("save_period", 30.0, "seconds (wall) between automatic saves; 0: only on "
          "shutdown and ~/save", 0.0, 1e6),
)
TEACHING_TOPICS = {"motor": contract.MOTOR_TARGET, "sensor": contract.SENSOR_TARGET,
                   "reward": contract.REWARD}


@dataclasses.dataclass
class Teaching:
    kind: str
    value: object  # np.ndarray or float
    stamp: int  # ns, the step it is meant for
    wall: float  # monotonic time of receipt


class HomeokineticNode(Node):
    def __init__(self, **kwargs):
        super().__init__("homeokinetic", **kwargs)
        # ranges and finiteness come from the Param table (built from PARAM_SPECS);
        # update_params validates again through the core on every change
        self.cfg = declare(self, CORE_PARAMS + NODE_PARAMS, on_change=self._on_param_change)
        self.mode = self.cfg["mode"]
        qos = contract.stream_qos(self.mode)
        self.ctl: Homeokinetic | None = None
        self.counters = {"steps": 0, "rejected_sensor_messages": 0,
                         "rejected_teaching_messages": 0, "saves": 0, "stale_events": 0,
                         "duplicate_sensor_messages": 0, "teaching_timeouts": 0}
        self._sensor: tuple[np.ndarray, int] | None = None  # newest (x, stamp)
        self._sensor_wall = time.monotonic()
        self._stale = False
        self._last_stamp = -1
        self._last_answer: JointState | None = None
        self._teaching: dict[str, Teaching] = {}
        self._step_walls: list[float] = []
        self._pending_since: float | None = None
        self._teacher_absent = False
        self._last_guidance_text: str | None = None
        self._last_save = time.monotonic()

        self.pub_motors = self.create_publisher(JointState, contract.MOTORS, qos)
        self.pub_errors = self.create_publisher(JointState, "~/errors", contract.MONITOR_QOS)
        self.pub_c = self.create_publisher(Float64MultiArray, "~/C", contract.MONITOR_QOS)
        self.pub_a = self.create_publisher(Float64MultiArray, "~/A", contract.MONITOR_QOS)
        self.pub_guidance = self.create_publisher(String, "~/guidance", contract.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.create_subscription(JointState, contract.SENSORS, self._on_sensors, qos)
        for kind, topic in TEACHING_TOPICS.items():
            self.create_subscription(JointState, topic,
                                     lambda msg, k=kind: self._on_teaching(k, msg),
                                     contract.TEACHING_QOS)
        self.create_service(Trigger, "~/save", self._srv_save)
        self.create_service(Trigger, "~/reset", self._srv_reset)

        warm_up()  # compile (or load) the kernels now, not inside the first step
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.mode == "realtime":
            self.create_timer(1.0 / self.cfg["rate_hz"], self._realtime_tick)
        self.create_timer(0.02, self._watchdog, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self._load_state()

    # ------------------------------------------------------------ parameters
    def _core_params(self, cfg: dict | None = None) -> HomeokineticParams:
        return HomeokineticParams.from_dict(self.cfg if cfg is None else cfg)

    def _on_param_change(self, changes: dict) -> None:
        new = {**self.cfg, **changes}
        if self.ctl is not None and any(s.name in changes for s in PARAM_SPECS):
            # raises ValueError -> the change is refused, nothing changed
            self.ctl.update_params(**self._core_params(new).runtime_values())
        self.cfg.update(changes)

    # ------------------------------------------------------------ state file
    def _load_state(self) -> None:
        path = self.cfg["state_file"]
        if not path or not Path(path).exists():
            return
        try:
            ctl = Homeokinetic.from_file(path)
            ctl.update_params(**self._core_params().runtime_values())
        except (ValueError, KeyError, OSError) as exc:
            broken = Path(path).with_suffix(Path(path).suffix + ".corrupt")
            Path(path).replace(broken)
            self.get_logger().error(f"state file {path} unreadable ({exc}); moved to "
                                    f"{broken}, starting fresh")
            return
        self.ctl = ctl
        self.get_logger().info(f"loaded learned state from {path} (t = {ctl.t} steps)")

    def save_state(self) -> str:
        path = self.cfg["state_file"]
        if not path:
            return "no state_file set"
        if self.ctl is None:
            return "nothing learned yet"
        self.ctl.save(path)
        self.counters["saves"] += 1
        self._last_save = time.monotonic()
        return f"saved to {path}"

    def destroy_node(self):
        try:
            msg = self.save_state()
            self.get_logger().info(f"shutdown: {msg}")
        except OSError as exc:
            self.get_logger().error(f"shutdown save failed: {exc}")
        return super().destroy_node()

    # ------------------------------------------------------------ inputs
    def _ensure_controller(self, n: int) -> None:
        if self.ctl is None:
            m = self.cfg["n_motors"] or n
            self.ctl = Homeokinetic(n, m, self._core_params())
            self.get_logger().info(f"controller created: {n} sensors, {m} motors")

    def _on_sensors(self, msg: JointState) -> None:
        n = self.ctl.n if self.ctl is not None else len(msg.position)
        try:
            if n == 0:
                raise contract.BadMessage("sensor message: no values")
            x = contract.vector_from_msg(msg, n, "sensor message")
        except contract.BadMessage as exc:
            self.counters["rejected_sensor_messages"] += 1
            self.get_logger().warning(f"dropped: {exc}", throttle_duration_sec=2.0)
            return
        self._ensure_controller(n)
        self._sensor = (x, contract.stamp_ns(msg.header.stamp))
        self._sensor_wall = time.monotonic()
        if self._stale:
            self._stale = False
            self.get_logger().info("sensors are back: learning resumes")
        if self.mode == "lockstep":
            self._pending_since = time.monotonic()
            self._try_lockstep()

    def _on_teaching(self, kind: str, msg: JointState) -> None:
        try:
            if kind == "reward":
                value = contract.scalar_from_msg(msg, "reward")
            else:
                size = None if self.ctl is None else (self.ctl.m if kind == "motor"
                                                      else self.ctl.n)
                if size is None:
                    return  # no controller yet: nothing to teach
                value = contract.vector_from_msg(msg, size, f"{kind} target")
        except contract.BadMessage as exc:
            self.counters["rejected_teaching_messages"] += 1
            self.get_logger().warning(f"dropped: {exc}", throttle_duration_sec=2.0)
            return
        self._teaching[kind] = Teaching(kind, value, contract.stamp_ns(msg.header.stamp),
                                        time.monotonic())
        self._teacher_absent = False
        if self.mode == "lockstep":
            self._try_lockstep()

    # ------------------------------------------------------------ stepping
    def _guided(self, stamp: int) -> bool:
        """Does guidance apply at the step answering the reading `stamp`?"""
        return self.cfg["gamma"] > 0 and stamp >= self.cfg["guidance_start"] * contract.NS_PER_S

    def _guidance_for(self, stamp: int) -> list[Teaching]:
        """Teaching to apply at the step answering the sensor reading `stamp`."""
        if not self._guided(stamp):
            return []
        now = time.monotonic()
        out = []
        for t in self._teaching.values():
            if self.mode == "lockstep" and self.cfg["wait_for_teaching"]:
                if t.stamp == stamp:
                    out.append(t)
            elif now - t.wall <= self.cfg["teaching_timeout"]:
                out.append(t)
        return out

    def _try_lockstep(self) -> None:
        if self._sensor is None or self._pending_since is None:
            return
        x, stamp = self._sensor
        if stamp == self._last_stamp:
            # the bridge asks again (our answer was lost): answer again, learn once
            self.counters["duplicate_sensor_messages"] += 1
            self._pending_since = None
            if self._last_answer is not None:
                self.pub_motors.publish(self._last_answer)
            return
        if (self.cfg["wait_for_teaching"] and not self._teacher_absent and self._guided(stamp)
                and not any(t.stamp == stamp for t in self._teaching.values())):
            if time.monotonic() - self._pending_since < self.cfg["teaching_wait"]:
                return  # wait (bounded) for this step's teaching
            self._teacher_absent = True
            self.counters["teaching_timeouts"] += 1
            self.get_logger().warning(
                f"no teaching for step {stamp / 1e9:.2f} s within {self.cfg['teaching_wait']} s: "
                "stepping without it, and not waiting again until the teacher is back")
        self._pending_since = None
        self._step(x, stamp)

    def _realtime_tick(self) -> None:
        if self._sensor is None or self._stale:
            return
        x, stamp = self._sensor
        if stamp == self._last_stamp:
            return  # no new reading since the last tick: do not learn twice from it
        self._step(x, stamp)

    def _step(self, x: np.ndarray, stamp: int) -> None:
        ctl = self.ctl
        teaching = self._guidance_for(stamp)
        for t in teaching:
            try:
                if t.kind == "motor":
                    ctl.set_motor_teaching(t.value)
                elif t.kind == "sensor":
                    ctl.set_sensor_teaching(t.value)
                else:
                    ctl.set_reward(t.value)
            except ValueError as exc:
                self.counters["rejected_teaching_messages"] += 1
                self.get_logger().warning(f"teaching not applied: {exc}",
                                          throttle_duration_sec=2.0)
        y = ctl.step(x)
        self._last_stamp = stamp
        self.counters["steps"] += 1
        self._step_walls.append(time.monotonic())
        answer = contract.vector_msg(y, self._motor_names(), stamp)
        self._last_answer = answer
        self.pub_motors.publish(answer)
        self._publish_monitoring(stamp, teaching)
        if (self.cfg["save_period"] > 0 and self.cfg["state_file"]
                and time.monotonic() - self._last_save > self.cfg["save_period"]):
            self.save_state()

    def _motor_names(self) -> list[str]:
        names = [n for n in self.cfg["motor_names"] if n]
        m = self.ctl.m
        return names if len(names) == m else [f"y{i}" for i in range(m)]

    def _watchdog(self) -> None:
        if self.mode == "lockstep":
            self._try_lockstep()  # teaching wait may have expired
        if self.ctl is None or self._stale:
            return
        if time.monotonic() - self._sensor_wall > self.cfg["sensor_timeout"]:
            self._stale = True
            self.counters["stale_events"] += 1
            if self.mode == "lockstep":
                # the bridge holds the physics until it gets an answer; a zero command
                # stamped like the last reading would be taken as that answer
                self.get_logger().warning(
                    f"no sensors for {self.cfg['sensor_timeout']} s: waiting for the bridge")
                return
            self.get_logger().warning(
                f"no sensors for {self.cfg['sensor_timeout']} s: learning stopped, "
                "motors zeroed")
            stamp = self._sensor[1] if self._sensor else 0
            self.pub_motors.publish(contract.vector_msg(np.zeros(self.ctl.m),
                                                        self._motor_names(), stamp))

    # ------------------------------------------------------------ monitoring
    def _publish_monitoring(self, stamp: int, teaching: list[Teaching]) -> None:
        e = self.ctl.errors
        self.pub_errors.publish(contract.vector_msg(
            [e.prediction, e.postdiction, e.teaching or 0.0, float(e.teaching is not None)],
            ["prediction_error", "postdiction_error", "teaching_error", "teaching_applied"],
            stamp))
        self.pub_c.publish(matrix_msg(self.ctl.C, ("motors", "sensors")))
        self.pub_a.publish(matrix_msg(self.ctl.A, ("sensors", "motors")))
        text = self._guidance_text(teaching)
        if text != self._last_guidance_text:
            self._last_guidance_text = text
            self.pub_guidance.publish(String(data=text))

    def _guidance_text(self, teaching: list[Teaching]) -> str:
        if not teaching:
            return "none (pure homeokinesis)"
        return ", ".join(sorted(t.kind for t in teaching)) + f" (gamma={self.cfg['gamma']:g})"

    def _publish_diagnostics(self) -> None:
        now = time.monotonic()
        self._step_walls = [t for t in self._step_walls if now - t <= 2.0]
        rate = len(self._step_walls) / 2.0
        status = DiagnosticStatus(name="homeokinetic", hardware_id=self.get_namespace())
        rejected = (self.counters["rejected_sensor_messages"]
                    + self.counters["rejected_teaching_messages"])
        core = self.ctl.counters if self.ctl is not None else None
        if self._stale:
            status.level, status.message = DiagnosticStatus.ERROR, "sensors stale"
        elif rejected or (core and core.rejected_steps):
            status.level, status.message = DiagnosticStatus.WARN, "rejected inputs or steps"
        else:
            status.level, status.message = DiagnosticStatus.OK, "running"
        values = {**self.counters, "loop_rate_hz": f"{rate:.1f}",
                  "sensor_age_s": f"{now - self._sensor_wall:.3f}", "stale": self._stale,
                  "rejected_steps": core.rejected_steps if core else 0,
                  "gamma": self.cfg["gamma"], "learning_steps": self.ctl.t if self.ctl else 0}
        status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.get_clock().now().to_msg()
        self.pub_diag.publish(msg)

    # ------------------------------------------------------------ services
    def _srv_save(self, request, response):
        try:
            response.message = self.save_state()
            response.success = response.message.startswith("saved")
        except OSError as exc:
            response.success, response.message = False, f"save failed: {exc}"
        return response

    def _srv_reset(self, request, response):
        if self.ctl is not None:
            self.ctl.reset()
        self._teaching.clear()
        response.success, response.message = True, "controller reset to its initial state"
        return response


def matrix_msg(mat: np.ndarray, labels: tuple[str, str]) -> Float64MultiArray:
    """A matrix with its shape in the layout (row-major)."""
    rows, cols = mat.shape
    msg = Float64MultiArray()
    msg.layout.dim = [MultiArrayDimension(label=labels[0], size=rows, stride=rows * cols),
                      MultiArrayDimension(label=labels[1], size=cols, stride=cols)]
    msg.data = [float(v) for v in mat.ravel()]
    return msg


def main(args=None) -> None:
    run(HomeokineticNode, args)


if __name__ == "__main__":
    main()
