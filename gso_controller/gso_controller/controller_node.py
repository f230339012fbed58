"""`ros2 run gso_controller homeokinetic`: the homeokinetic controller node.

A thin shell around `homeokinesis.Homeokinetic`:
- its size comes from the parameters `n_sensors`, `n_motors` (or from a state
  file that matches them, or from `sensor_joints`); with none of them, from the first
  sensor message (1 to 1000 values, said in the log); after that a reading of another
  size is rejected and counted;
- `mode` realtime or lockstep: the two strategies of loops.py (what takes the sensor
  stream, when a step is due, what a stale stream does).
Stamps: in realtime a reading older than the last one used (or more than
`stamp_tolerance` ahead of the node clock) is rejected, unless the clock itself
jumped back (a bridge reset, with use_sim_time); in lock-step a lower stamp is
the bridge's reset. Either is a documented reset: one step without learning.
Teaching arrives on `teaching/*`; gamma and the learning rates are runtime
parameters. Sensors stale (or all rejected) for `sensor_timeout` (wall time): no
learning, reported (realtime: zero motors); resumes when they return. The learned
state is saved to `state_file` on shutdown, every `save_period` s and on `~/save`;
see state_file.py for what happens to a file that is damaged or not ours.
"""

from __future__ import annotations

import time
from pathlib import Path
from types import SimpleNamespace

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

import gso_msgs_py as contract
from gso_msgs_py.diagnostics import ERROR, OK, WARN, publish_status
from gso_msgs_py.graph_watch import GraphWatch
from gso_msgs_py.node_main import release_freed_memory, run
from gso_msgs_py.node_params import StartupError, check_overrides, declare

from . import controller_params, guidance, state_file
from .homeokinesis import CONTROLLERS, Controller, params_from_saved, warm_up
from .intake import Refused, StampPolicy, Teaching, TeachingBoard
from .loops import LOOPS
from .state_file import MAX_SIZE
from .teachers import apply_teaching

BIG_MESSAGE = 1 << 20  # bytes: a refused message this big is followed by a malloc_trim
TEACHING_TOPICS = {"motor_target": contract.MOTOR_TARGET,
                   "sensor_target": contract.SENSOR_TARGET, "reward": contract.REWARD}


def core_params(cfg: dict):
    """The core's parameters from the node's (ValueError with the reason)."""
    return CONTROLLERS[cfg["controller"]].params_class.from_dict(cfg)


class HomeokineticNode(Node):
    def __init__(self, strict_params: bool = True, **kwargs):
        """strict_params: refuse to start with a parameter the node does not have (the
        one-process stack checks its three nodes together instead)."""
        super().__init__("homeokinetic", **kwargs)
        # the table follows the controller kind and the values given (a derived default);
        # every change (and the start configuration) is validated through the core's
        # parameter class, whether or not a step has been taken yet
        given = {k: p.value for k, p in getattr(self, "_parameter_overrides", {}).items()}
        try:
            self.core_specs = controller_params.core_specs(
                given.get("controller", controller_params.CONTROLLER.default), given)
        except ValueError as exc:
            raise StartupError(f"parameter {exc}") from None
        table = (controller_params.CONTROLLER, *self.core_specs, *controller_params.NODE_PARAMS)
        self.cfg = declare(self, table, validate=lambda cfg, changes: core_params(cfg),
                           apply=self._apply_params)
        if strict_params:
            check_overrides(self)
        self.mode = self.cfg["mode"]
        self.throttled = contract.Throttled(self.get_logger())
        self.counters = {"steps": 0, "rejected_sensor_messages": 0, "old_stamps": 0,
                         "clock_resets": 0, "rejected_teaching_messages": 0, "saves": 0,
                         "save_failures": 0, "stale_events": 0,
                         "duplicate_sensor_messages": 0, "contested_readings": 0,
                         "teaching_timeouts": 0,
                         "ticks_without_reading": 0, "superseded_sensor_messages": 0}
        self._sensor_wall = time.monotonic()  # newest usable reading
        self._arrival_wall = -1e9  # newest sensor message of any kind
        self.stale = False
        self.last_answer: JointState | None = None
        self._step_walls: list[float] = []
        log = self.get_logger()
        self.board = TeachingBoard()
        self.readings = StampPolicy(self.mode, self.cfg["stamp_tolerance"], self.counters, log,
                                    on_reset=self.board.clear)
        self._last_guidance_text: str | None = None
        self._last_save = time.monotonic()
        self._last_save_error = ""
        self._trim_due = False  # big messages were refused: give their memory back

        self.watch = GraphWatch(self, {contract.SENSORS: "the robot (one bridge)"})
        self.loop = LOOPS[self.mode](self)  # the sensor stream's reader, and the timer
        self.pub_motors = self.create_publisher(
            JointState, contract.MOTORS, contract.stream_qos(self.mode),
            event_callbacks=self.watch.events("motors", True))
        self.pub_commands = None
        if self.cfg["motor_interface"] == "float64_multi_array":
            self.pub_commands = self.create_publisher(
                Float64MultiArray, "commands",
                contract.keep_last(10, reliable=self.cfg["command_reliability"] == "reliable"),
                event_callbacks=self.watch.events("commands", True))
        self.pub_errors = self.create_publisher(JointState, "~/errors", contract.MONITOR_QOS)
        self.pub_c = self.create_publisher(Float64MultiArray, "~/C", contract.MONITOR_QOS)
        self.pub_a = self.create_publisher(Float64MultiArray, "~/A", contract.MONITOR_QOS)
        self.pub_guidance = self.create_publisher(String, "~/guidance", contract.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        for kind, topic in TEACHING_TOPICS.items():
            self.create_subscription(JointState, topic,
                                     lambda data, k=kind: self._on_teaching(k, data),
                                     contract.TEACHING_QOS, raw=True)
        self.create_service(Trigger, "~/save", self._srv_save,
                            qos_profile=contract.SERVICE_QOS)
        self.create_service(Trigger, "~/reset", self._srv_reset,
                            qos_profile=contract.SERVICE_QOS)

        warm_up()  # compile (or load) the kernels now, not inside the first step
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(0.02, self._watchdog, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        # last (the callbacks above run only once spinning starts), so that the node is
        # complete when it says "loaded": refuses to start on a state file that is not
        # ours or does not fit
        self.ctl: Controller | None = self._create_controller()
        self._adopt_failed: tuple[int, str] | None = None  # (size, why) it cannot take
        if self.ctl is None:
            self.get_logger().info(
                f"n_sensors is not set: the controller takes its size from the first message "
                f"on {self.resolve_topic_name(contract.SENSORS)} (1 to {MAX_SIZE} values); "
                "or give -p n_sensors:=N")
        else:
            self._robot_interface()

    def _robot_interface(self) -> None:
        """sensor_joints, sensor_scale/offset, motor_scale checked against the sizes."""
        n, m = self.ctl.n, self.ctl.m
        joints = [j for j in self.cfg["sensor_joints"] if j]
        if joints and len(joints) != n:
            raise StartupError(f"sensor_joints names {len(joints)} joints, the controller has "
                               f"n_sensors = {n}")
        if len(set(joints)) != len(joints):
            raise StartupError(f"sensor_joints names a joint twice: {joints}")
        self._sensor_joints = joints

        def per_channel(name: str, size: int) -> np.ndarray:
            values = np.array(self.cfg[name], dtype=np.float64)
            if len(values) not in (1, size):
                raise StartupError(f"{name} needs 1 or {size} values, got {len(values)}")
            if not np.all(np.isfinite(values)):
                raise StartupError(f"{name} must be finite, got {values.tolist()}")
            return np.broadcast_to(values, (size,)).copy()
        scale, offset = per_channel("sensor_scale", n), per_channel("sensor_offset", n)
        if np.any(scale == 0):
            raise StartupError("sensor_scale must not be 0 (the sensor would read nothing)")
        identity = np.all(scale == 1.0) and np.all(offset == 0.0)
        self._sensor_map = None if identity else (scale, offset)  # (none: x as published)
        self._motor_scale = per_channel("motor_scale", m)

    # ------------------------------------------------------------ parameters
    def _apply_params(self, changes: dict) -> None:
        if getattr(self, "ctl", None) is not None and any(
                s.name in changes for s in self.core_specs):
            self.ctl.update_params(**core_params(self.cfg).runtime_values())

    # ------------------------------------------------------------ state file
    def _create_controller(self, adopted: int = 0) -> Controller | None:
        """The controller from the parameters, with the learned state of
        `state_file` when there is a usable one. StartupError (the node does not
        start, the file is left as it is) for a file that is not ours or a size
        that does not fit; a damaged file of ours is moved aside (.corrupt.N). None:
        no size is known yet (n_sensors 0, no state file, no sensor_joints): the first
        sensor message gives it (`adopted`)."""
        params = core_params(self.cfg)
        n, m = self.cfg["n_sensors"] or adopted, self.cfg["n_motors"]
        path = self.cfg["state_file"]
        saved = self._read_state_file(path) if path else None
        joints = [j for j in self.cfg["sensor_joints"] if j]
        if n == 0:
            if saved is None and not joints:
                return None
            n, m = (saved.n, m or saved.m) if saved is not None else (len(joints), m)
        m = m or n
        if saved is not None and saved.kind != self.cfg["controller"]:
            raise StartupError(
                f"state file {path} was written by the {saved.kind} controller, the node runs "
                f"{self.cfg['controller']} (parameter controller); it is left untouched")
        if saved is not None and (saved.n, saved.m) != (n, m):
            raise StartupError(
                f"state file {path} is for {saved.n} sensors x {saved.m} motors, the node is "
                f"set to {n} x {m} (n_sensors, n_motors): another robot's state? Choose "
                "another state_file or fix the sizes")
        ctl = CONTROLLERS[self.cfg["controller"]](n, m, params)
        if saved is not None:
            self._restore(ctl, saved, path)
        self.get_logger().info(f"controller: {n} sensors, {m} motors")
        return ctl

    def _read_state_file(self, path: str) -> state_file.Saved | None:
        log = self.get_logger()
        for tmp in state_file.clean_temps(path):
            log.warning(f"removed {tmp}, left by an interrupted save")
        try:
            return state_file.read(path)
        except FileNotFoundError:
            return None
        except state_file.NotOurs as exc:
            raise StartupError(f"state_file: {exc}; it is left untouched. Point state_file "
                               "at a new path or at a file this controller wrote") from None
        except PermissionError as exc:
            raise StartupError(f"state_file {path} cannot be read ({exc.strerror}); it is "
                               "left untouched") from None
        except state_file.Damaged as exc:
            self._set_aside(path, exc)
            return None

    def _set_aside(self, path: str, damage: Exception) -> None:
        """A damaged state file of ours kept as <file>.corrupt.N, the node starting fresh;
        StartupError (one line, the file untouched) where it cannot be moved (a read-only
        folder, /proc: it was a FileNotFoundError / PermissionError traceback)."""
        try:
            kept = state_file.quarantine(path)
        except OSError as exc:
            raise StartupError(f"state_file {path} is damaged ({damage}) and cannot be kept "
                               f"aside as {Path(path).name}.corrupt.N "
                               f"({exc.strerror or exc}); it is left untouched: remove it or "
                               "point state_file at a new path") from None
        self.get_logger().error(f"state file damaged ({damage}): kept as {kept}, "
                                "starting fresh")

    def _restore(self, ctl: Controller, saved: state_file.Saved, path: str) -> None:
        """Learned state from the file, parameters from the node (reported where the
        file's start-only parameters differ)."""
        mine = core_params(self.cfg)
        try:
            params_from_saved(saved.params, type(ctl))
            ctl.restore({"kind": saved.kind, "n": saved.n, "m": saved.m, "state": saved.state,
                         "params": saved.params, "counters": saved.counters}, params=mine)
        except ValueError as exc:
            self._set_aside(path, exc)
            return
        differ = [f"{s.name}: file {saved.params.get(s.name)}, node {getattr(mine, s.name)}"
                  for s in self.core_specs
                  if not s.runtime and saved.params.get(s.name) != getattr(mine, s.name)]
        if differ:
            self.get_logger().warning(
                "state file start-only parameters differ from the node's; the node's are "
                "used: " + "; ".join(differ))
        self.get_logger().info(f"loaded learned state from {path} (t = {ctl.t} steps)")

    def save_state(self) -> str:
        path = self.cfg["state_file"]
        if not path:
            return "no state_file set"
        if self.ctl is None:
            return "nothing to save: no sensor message has sized the controller yet"
        self._last_save = time.monotonic()
        try:
            written = self.ctl.save(path)
        except OSError as exc:
            self.counters["save_failures"] += 1
            self._last_save_error = f"{exc.strerror or exc} ({path})"
            self.get_logger().error(f"save failed: {self._last_save_error}; retried in "
                                    f"{self.cfg['save_period']:g} s",
                                    throttle_duration_sec=10.0)
            raise
        self.counters["saves"] += 1
        self._last_save_error = ""
        return f"saved to {written}"

    def destroy_node(self):
        try:
            self.get_logger().info(f"shutdown: {self.save_state()}")
        except OSError as exc:
            self.get_logger().error(f"shutdown save failed: {exc}")
        return super().destroy_node()

    # ------------------------------------------------------------ inputs
    def _adopt(self, data: bytes) -> bool:
        """The first sensor message sizes the controller (n_sensors not given)."""
        try:
            n = contract.vector_size_from_raw(data, MAX_SIZE, "first sensor message")
            if self._adopt_failed and self._adopt_failed[0] == n:  # (not rebuilt each time)
                raise StartupError(self._adopt_failed[1])
            self.ctl = self._create_controller(adopted=n)
            self._robot_interface()
        except contract.BadMessage as exc:
            self._reject(Refused(str(exc)))
            return False
        except StartupError as exc:  # (sensor_scale etc. of another size: said once)
            self.ctl = None
            if self._adopt_failed is None:
                self.get_logger().error(f"cannot size the controller by the first sensor "
                                        f"message ({n} values): {exc}")
            self._adopt_failed = (n, str(exc))
            self._reject(Refused(str(exc)))
            return False
        self.get_logger().info(
            f"n_sensors = {self.ctl.n}, n_motors = {self.ctl.m}: taken from the first sensor "
            f"message; every later one must have {self.ctl.n} values")
        return True

    def reading(self, data: bytes) -> tuple[np.ndarray, int] | None:
        """A serialized sensor message checked for size, values and stamp; None
        (counted, reason kept for /diagnostics) when it must not be used."""
        self._arrival_wall = time.monotonic()
        if self.ctl is None and not self._adopt(data):
            return None
        try:
            if self._sensor_joints:
                x, stamp = contract.joints_from_raw(data, self._sensor_joints,
                                                    self.cfg["sensor_field"], "sensor message")
            else:
                x, stamp = contract.vector_from_raw(data, self.ctl.n, "sensor message")
            if self._sensor_map is not None:
                scale, offset = self._sensor_map
                x = scale * (x - offset)
        except contract.BadMessage as exc:
            self.watch.refused(exc, "sensor", lambda got, expected: (
                f"sensor messages have {got} values, but n_sensors is {expected}: every one "
                f"is refused. The controller does not run: start it with n_sensors:={got} "
                "(and the robot's n_motors)"))
            return self._reject(Refused(str(exc)))
        try:
            return self.readings.admit(x, stamp, self.get_clock().now().nanoseconds)
        except Refused as refused:
            return self._reject(refused)

    def _reject(self, refused: Refused) -> None:
        if refused.counter:
            self.counters[refused.counter] += 1
        self.readings.last_rejection = refused.reason
        self.throttled.warning("sensor", f"dropped: {refused.reason}")
        return None

    def use(self, reading: tuple[np.ndarray, int]) -> None:
        self.readings.current = reading
        self._sensor_wall = time.monotonic()
        if self.stale:
            self.stale = False
            self.get_logger().info("sensors are back: learning resumes")

    def _on_teaching(self, kind: str, data: bytes) -> None:
        if self.ctl is None:  # (sized by the first sensor message: not yet)
            self.counters["rejected_teaching_messages"] += 1
            self.throttled.warning("teaching", "teaching dropped: no controller yet (it is "
                                   "sized by the first sensor message)")
            return
        try:
            if kind == "reward":
                value, stamp = contract.vector_from_raw(data, 1, "reward", allow_empty=True)
                value = float(value[0]) if len(value) else None
            else:
                size = self.ctl.m if kind == "motor_target" else self.ctl.n
                value, stamp = contract.vector_from_raw(data, size, f"{kind} target",
                                                        allow_empty=True)
                value = value if len(value) else None
        except contract.BadMessage as exc:
            self.counters["rejected_teaching_messages"] += 1
            self.throttled.warning("teaching", f"dropped: {exc}")
            self._trim_due = self._trim_due or len(data) > BIG_MESSAGE
            return
        self.board.put(Teaching(kind, value, stamp, time.monotonic()))
        self.loop.teaching_arrived()

    # ------------------------------------------------------------ stepping
    def guided(self, stamp: int) -> bool:
        """Does guidance apply at the step answering the reading `stamp`?"""
        return guidance.applies(self.cfg["gamma"], self.cfg["guidance_start"], stamp)

    def _guidance_for(self, stamp: int) -> list[Teaching]:
        """Teaching to apply at the step answering the sensor reading `stamp`."""
        if not self.guided(stamp):
            return []
        return self.board.for_step(stamp, time.monotonic(), self.loop.waits_for_teaching,
                                   self.cfg["teaching_timeout"])

    def step(self, x: np.ndarray, stamp: int) -> None:
        ctl = self.ctl
        teaching = self._guidance_for(stamp)
        for t in teaching:
            try:
                apply_teaching(ctl, t.kind, t.value)  # as the in-process runner does
            except ValueError as exc:
                self.counters["rejected_teaching_messages"] += 1
                self.throttled.warning("teaching", f"teaching not applied: {exc}")
        learns = self.readings.learns()  # (not while two publishers' readings disagree)
        if not learns and self.count_publishers(self.loop.sub.topic_name) <= 1:
            learns = True  # one publisher: a robot whose stamps repeat, not an impostor
        if self.readings.reset_pending or not learns:  # after a clock reset: act, not learn
            self.readings.reset_pending = False
            y = ctl.step_no_learning(x)
        else:
            y = ctl.step(x)
        self.readings.last_stamp = stamp
        self.counters["steps"] += 1
        self._step_walls.append(time.monotonic())
        answer = contract.vector_msg(y, self.motor_names(), stamp)
        self.last_answer = answer
        self.pub_motors.publish(answer)
        if self.pub_commands is not None:
            self.pub_commands.publish(Float64MultiArray(data=(self._motor_scale * y).tolist()))
        self._publish_monitoring(stamp, teaching)
        self._periodic_save()

    def _periodic_save(self) -> None:
        if (self.cfg["save_period"] > 0 and self.cfg["state_file"]
                and time.monotonic() - self._last_save > self.cfg["save_period"]):
            try:
                self.save_state()
            except OSError:
                pass  # counted, logged and reported; retried at the next period

    def motor_names(self) -> list[str]:
        names = [n for n in self.cfg["motor_names"] if n]
        m = self.ctl.m
        return names if len(names) == m else [f"y{i}" for i in range(m)]

    def _sensors_rejected(self) -> bool:
        """Messages arrive but none is usable (wrong size, NaN, old stamps, ...)."""
        return time.monotonic() - self._arrival_wall <= self.cfg["sensor_timeout"]

    def _watchdog(self) -> None:
        self.loop.watchdog()
        if self.stale or time.monotonic() - self._sensor_wall <= self.cfg["sensor_timeout"]:
            return
        self.stale = True
        self.counters["stale_events"] += 1
        self.loop.went_stale(f"sensor messages rejected ({self.readings.last_rejection})"
                             if self._sensors_rejected() else "no sensor messages")

    # ------------------------------------------------------------ monitoring
    def _publish_monitoring(self, stamp: int, teaching: list[Teaching]) -> None:
        text = self._guidance_text(teaching)
        if text != self._last_guidance_text:
            self._last_guidance_text = text
            self.pub_guidance.publish(String(data=text))
        if self.counters["steps"] % self.cfg["monitor_every"]:
            return
        # only for a listener (ros2 topic echo, a recorder, a plot): three messages per
        # step that nobody reads cost a lock-step run a third of its speed
        if self.pub_errors.get_subscription_count():
            e = self.ctl.errors
            self.pub_errors.publish(contract.vector_msg(
                [e.prediction, e.postdiction, e.teaching or 0.0, float(e.teaching is not None)],
                ["prediction_error", "postdiction_error", "teaching_error", "teaching_applied"],
                stamp))
        if self.pub_c.get_subscription_count():
            self.pub_c.publish(matrix_msg(self.ctl.C, ("motors", "sensors")))
        if self.pub_a.get_subscription_count():
            self.pub_a.publish(matrix_msg(self.ctl.A, ("sensors", "motors")))

    def _guidance_text(self, teaching: list[Teaching]) -> str:
        if not teaching:
            return "none (pure homeokinesis)"
        return ", ".join(sorted(t.kind for t in teaching)) + f" (gamma={self.cfg['gamma']:g})"

    def _publish_diagnostics(self) -> None:
        self.watch.check()
        if self._trim_due:  # after big messages: back to the baseline memory
            self._trim_due = False
            release_freed_memory()
        now = time.monotonic()
        self._step_walls = [t for t in self._step_walls if now - t <= 2.0]
        rate = len(self._step_walls) / 2.0
        rejected = (self.counters["rejected_sensor_messages"] + self.counters["old_stamps"]
                    + self.counters["rejected_teaching_messages"])
        core = self.ctl.counters if self.ctl is not None else SimpleNamespace(rejected_steps=0)
        rejecting = self.stale and self._sensors_rejected()
        if rejecting:
            level, message = ERROR, f"sensor messages rejected: {self.readings.last_rejection}"
        elif self.stale:
            level, message = ERROR, "sensors stale"
        elif self._last_save_error:
            level, message = WARN, f"state file save failing: {self._last_save_error}"
        elif rejected or core.rejected_steps:
            level, message = WARN, "rejected inputs or steps"
        else:
            level, message = OK, "running"
        values = {**self.counters, "loop_rate_hz": f"{rate:.1f}",
                  "sensor_age_s": f"{now - self._sensor_wall:.3f}",
                  "stale": self.stale and not rejecting, "sensors_rejected": rejecting,
                  "last_rejection": self.readings.last_rejection,
                  "last_save_error": self._last_save_error,
                  "rejected_steps": core.rejected_steps, "gamma": self.cfg["gamma"],
                  "learning_steps": self.ctl.t if self.ctl else 0,
                  "n_sensors": self.ctl.n if self.ctl else "from the first sensor message",
                  "n_motors": self.ctl.m if self.ctl else "from the first sensor message"}
        publish_status(self, self.pub_diag, "homeokinetic", self.get_namespace(), level,
                       message, values, self.watch)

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
        self.board.clear()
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
