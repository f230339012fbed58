"""`ros2 run gso_controller homeokinetic`: the homeokinetic controller node.

A thin shell around `homeokinesis.Homeokinetic`:
- its size comes from the parameters `n_sensors`, `n_motors` (or from a state
  file that matches them), never from a message: a reading of another size is
  rejected and counted;
- realtime: a `rate_hz` timer on the node clock (follows /clock with
  use_sim_time) takes the waiting sensor messages itself (a flood costs the loop
  only the reader's bounded history) and steps the core on the newest valid one;
- lockstep: each new sensor message is answered at once (optionally after
  waiting, bounded from the first time that step was seen, for the teaching
  stamped for it), with the same stamp.
Stamps: in realtime a reading older than the last one used (or more than
`stamp_tolerance` ahead of the node clock) is rejected, unless the clock itself
jumped back (a bridge reset, with use_sim_time); in lock-step a lower stamp is
the bridge's reset. Either is a documented reset: one step without learning.
Teaching arrives on `teaching/*`; gamma and the learning rates are runtime
parameters. Sensors stale (or all rejected) for
`sensor_timeout` (wall time): no learning, zero motors, reported; resumes when
they return. The learned state is saved to `state_file` on shutdown, every
`save_period` s and on `~/save`; see state_file.py for what happens to a file
that is damaged or not ours.
"""

from __future__ import annotations

import dataclasses
import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, MultiArrayDimension, String
from std_srvs.srv import Trigger

import gso_msgs_py as contract
from gso_msgs_py.graph_watch import GraphWatch
from gso_msgs_py.node_main import release_freed_memory, run
from gso_msgs_py.node_params import StartupError, check_overrides, declare

from . import controller_params, state_file
from .homeokinesis import CONTROLLERS, Controller, params_from_saved, warm_up
from .teachers import apply_teaching

MAX_TAKE = 5000  # sensor messages taken per realtime tick at most (the reader keeps 200)
BIG_MESSAGE = 1 << 20  # bytes: a refused message this big is followed by a malloc_trim
TEACHING_TOPICS = {"motor_target": contract.MOTOR_TARGET,
                   "sensor_target": contract.SENSOR_TARGET, "reward": contract.REWARD}


@dataclasses.dataclass
class Teaching:
    kind: str  # what the teacher produces: teachers.PRODUCES
    value: object  # np.ndarray or float; None: "nothing to teach at this step"
    stamp: int  # ns, the step it is meant for
    wall: float  # monotonic time of receipt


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
                         "duplicate_sensor_messages": 0, "teaching_timeouts": 0,
                         "ticks_without_reading": 0, "superseded_sensor_messages": 0}
        self._sensor: tuple[np.ndarray, int] | None = None  # newest usable (x, stamp)
        self._sensor_wall = time.monotonic()  # newest usable reading
        self._arrival_wall = -1e9  # newest sensor message of any kind
        self._last_rejection = ""
        self._unstamped = False  # an unstamped reading was seen (said once)
        self._stale = False
        self._last_stamp = -1
        self._reset_pending = False
        self._last_answer: JointState | None = None
        self._teaching: dict[str, Teaching] = {}
        self._step_walls: list[float] = []
        self._pending: tuple[int, float] | None = None  # (stamp, first seen) of a waiting step
        self._teacher_absent = False
        self._last_guidance_text: str | None = None
        self._last_save = time.monotonic()
        self._last_save_error = ""
        self._trim_due = False  # big messages were refused: give their memory back

        qos = contract.stream_qos(self.mode)
        self.watch = GraphWatch(self, {contract.SENSORS: "the robot (one bridge)"})
        self.pub_motors = self.create_publisher(JointState, contract.MOTORS, qos)
        self.pub_commands = None
        if self.cfg["motor_interface"] == "float64_multi_array":
            if self.mode == "lockstep":
                raise StartupError("motor_interface float64_multi_array is for a robot in "
                                   "real time (its commands carry no stamp): use mode realtime")
            self.pub_commands = self.create_publisher(
                Float64MultiArray, "commands",
                contract.keep_last(10, reliable=self.cfg["command_reliability"] == "reliable"))
        self.pub_errors = self.create_publisher(JointState, "~/errors", contract.MONITOR_QOS)
        self.pub_c = self.create_publisher(Float64MultiArray, "~/C", contract.MONITOR_QOS)
        self.pub_a = self.create_publisher(Float64MultiArray, "~/A", contract.MONITOR_QOS)
        self.pub_guidance = self.create_publisher(String, "~/guidance", contract.LATCHED_QOS)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        if self.mode == "realtime":  # taken in the control timer, never queued in the executor
            self.sub_sensors = self.create_subscription(
                JointState, contract.SENSORS, lambda _: None, contract.SENSOR_READER_QOS,
                raw=True, callback_group=contract.TakenByTheNode())
        else:
            self.sub_sensors = self.create_subscription(
                JointState, contract.SENSORS, self._on_sensors, qos, raw=True)
        for kind, topic in TEACHING_TOPICS.items():
            self.create_subscription(JointState, topic,
                                     lambda data, k=kind: self._on_teaching(k, data),
                                     contract.TEACHING_QOS, raw=True)
        self.create_service(Trigger, "~/save", self._srv_save)
        self.create_service(Trigger, "~/reset", self._srv_reset)

        warm_up()  # compile (or load) the kernels now, not inside the first step
        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        if self.mode == "realtime":
            self.create_timer(1.0 / self.cfg["rate_hz"], self._realtime_tick)
        self.create_timer(0.02, self._watchdog, clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        # last (the callbacks above run only once spinning starts), so that the node is
        # complete when it says "loaded": refuses to start on a state file that is not
        # ours or does not fit
        self.ctl = self._create_controller()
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
        if any(s.name in changes for s in self.core_specs):
            self.ctl.update_params(**core_params(self.cfg).runtime_values())

    # ------------------------------------------------------------ state file
    def _create_controller(self) -> Controller:
        """The controller from the parameters, with the learned state of
        `state_file` when there is a usable one. StartupError (the node does not
        start, the file is left as it is) for a file that is not ours or a size
        that does not fit; a damaged file of ours is moved aside (.corrupt.N)."""
        params = core_params(self.cfg)
        n, m = self.cfg["n_sensors"], self.cfg["n_motors"]
        path = self.cfg["state_file"]
        saved = self._read_state_file(path) if path else None
        if n == 0:
            if saved is None:
                raise StartupError("n_sensors is not set: give the robot's number of sensors "
                                   "(e.g. -p n_sensors:=3) or a state_file to continue from")
            n, m = saved.n, m or saved.m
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
            kept = state_file.quarantine(path)
            log.error(f"state file damaged ({exc}): kept as {kept}, starting fresh")
            return None

    def _restore(self, ctl: Controller, saved: state_file.Saved, path: str) -> None:
        """Learned state from the file, parameters from the node (reported where the
        file's start-only parameters differ)."""
        mine = core_params(self.cfg)
        try:
            params_from_saved(saved.params, type(ctl))
            ctl.restore({"kind": saved.kind, "n": saved.n, "m": saved.m, "state": saved.state,
                         "params": saved.params, "counters": saved.counters}, params=mine)
        except ValueError as exc:
            kept = state_file.quarantine(path)
            self.get_logger().error(f"state file damaged ({exc}): kept as {kept}, "
                                    "starting fresh")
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
    def _reading(self, data: bytes) -> tuple[np.ndarray, int] | None:
        """A serialized sensor message checked for size, values and stamp; None
        (counted, reason kept for /diagnostics) when it must not be used."""
        self._arrival_wall = time.monotonic()
        try:
            if self._sensor_joints:
                x, stamp = contract.joints_from_raw(data, self._sensor_joints,
                                                    self.cfg["sensor_field"], "sensor message")
            else:
                x, stamp = contract.vector_from_raw(data, self.ctl.n, "sensor message")
            if self._sensor_map is not None:
                scale, offset = self._sensor_map
                x = scale * (x - offset)
            now = self.get_clock().now().nanoseconds
            if stamp == 0 and now > 0 and self.mode == "realtime" and (
                    self._unstamped or self._last_stamp == 0):
                # a second reading stamped 0: an unstamped robot (many hobby drivers), its
                # arrival time stands in (the first may be a simulation's time 0)
                if not self._unstamped:
                    self._unstamped = True
                    self.get_logger().warning("sensor messages carry no stamp (0): their "
                                              "arrival time is used instead")
                stamp = now
            lead = round(self.cfg["stamp_tolerance"] * contract.NS_PER_S)
            if now > 0 and stamp > now + lead:
                raise contract.BadMessage(f"sensor message stamped {stamp / 1e9:.3f} s, "
                                          f"ahead of the clock ({now / 1e9:.3f} s)")
        except contract.BadMessage as exc:
            self.watch.refused(exc, "sensor messages", "n_sensors is",
                               f"The controller does not run: start it with n_sensors:="
                               f"{getattr(exc, 'got', 0)} (and the robot's n_motors)")
            return self._reject(str(exc))
        if stamp < self._last_stamp:
            # realtime: an old reading unless the clock went back too. Lock-step: the bridge
            # is the only source of readings and a lower stamp is its reset or restart
            if self.mode == "realtime" and self.get_clock().now().nanoseconds >= self._last_stamp:
                self.counters["old_stamps"] += 1
                return self._reject(f"sensor message stamped {stamp / 1e9:.3f} s, older "
                                    f"than the last one used ({self._last_stamp / 1e9:.3f} s)",
                                    counter=None)
            # a new episode (bridge reset), not a transition to learn from
            self.counters["clock_resets"] += 1
            self.get_logger().info(f"time went back to {stamp / 1e9:.3f} s: reset, the next "
                                   "step does not learn")
            self._last_stamp = -1
            self._reset_pending = True
            self._teaching.clear()
        return x, stamp

    def _reject(self, reason: str, counter: str | None = "rejected_sensor_messages") -> None:
        if counter:
            self.counters[counter] += 1
        self._last_rejection = reason
        self.throttled.warning("sensor", f"dropped: {reason}")
        return None

    def _use(self, reading: tuple[np.ndarray, int]) -> None:
        self._sensor = reading
        self._sensor_wall = time.monotonic()
        if self._stale:
            self._stale = False
            self.get_logger().info("sensors are back: learning resumes")

    def _take_sensors(self) -> bool:
        """realtime: take the waiting sensor messages (cheap, raw), then check them from
        the newest back until a usable reading is found; the older ones are superseded
        and never parsed. A flood therefore costs about (messages since the robot's
        last reading) checks per tick. Of readings with one stamp the first received is
        used, the others count as duplicates (a copy with other values must not replace
        the robot's reading). True if there is a reading not yet stepped on."""
        waiting = []
        while len(waiting) < MAX_TAKE and (data := contract.take_raw(self.sub_sensors)):
            waiting.append(data)
        chosen, chosen_i = None, len(waiting)
        for i in range(len(waiting) - 1, -1, -1):
            reading = self._reading(waiting[i])
            if reading is None:
                continue
            if reading[1] == self._last_stamp:
                self._duplicate(reading[1])
                if chosen is None:
                    continue  # the reading already used: never learned twice
                break
            if chosen is None:
                if self._sensor is None or reading[1] >= self._sensor[1] or \
                        self._reset_pending:
                    chosen, chosen_i = reading, i
                continue
            if reading[1] != chosen[1]:
                break  # older: superseded
            self._duplicate(chosen[1])  # the same stamp received earlier: that one wins
            chosen, chosen_i = reading, i
        if chosen is not None:
            self._use(chosen)
            self.counters["superseded_sensor_messages"] += chosen_i
        return self._sensor is not None and self._sensor[1] != self._last_stamp

    def _duplicate(self, stamp: int) -> None:
        self.counters["duplicate_sensor_messages"] += 1
        self._last_rejection = (f"a second reading stamped {stamp / 1e9:.3f} s (the first "
                                "one is used)")

    def _on_sensors(self, data: bytes) -> None:  # lockstep
        reading = self._reading(data)
        if reading is None:
            return
        self._use(reading)
        stamp = reading[1]
        if self._pending is None or self._pending[0] != stamp:
            self._pending = (stamp, time.monotonic())  # a re-publication keeps the first time
        self._try_lockstep()

    def _on_teaching(self, kind: str, data: bytes) -> None:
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
        self._teaching[kind] = Teaching(kind, value, stamp, time.monotonic())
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
            if t.value is None:
                continue  # "nothing to teach at this step"
            if self.mode == "lockstep" and self.cfg["wait_for_teaching"]:
                if t.stamp == stamp:
                    out.append(t)
            elif now - t.wall <= self.cfg["teaching_timeout"]:
                out.append(t)
        return out

    def _try_lockstep(self) -> None:
        if self._sensor is None or self._pending is None:
            return
        x, stamp = self._sensor
        if stamp == self._last_stamp:
            # the bridge asks again (our answer was lost): answer again, learn once
            self.counters["duplicate_sensor_messages"] += 1
            self._pending = None
            if self._last_answer is not None:
                self.pub_motors.publish(self._last_answer)
            return
        if (self.cfg["wait_for_teaching"] and not self._teacher_absent and self._guided(stamp)
                and not any(t.stamp == stamp for t in self._teaching.values())):
            if time.monotonic() - self._pending[1] < self.cfg["teaching_wait"]:
                return  # wait (bounded from the first time this step was seen)
            self._teacher_absent = True
            self.counters["teaching_timeouts"] += 1
            self.get_logger().warning(
                f"no teaching for step {stamp / 1e9:.2f} s within {self.cfg['teaching_wait']} s: "
                "stepping without it, and not waiting again until the teacher is back")
        self._pending = None
        self._step(x, stamp)

    def _realtime_tick(self) -> None:
        if self._take_sensors() and not self._stale:
            self._step(*self._sensor)
        else:
            self.counters["ticks_without_reading"] += 1

    def _step(self, x: np.ndarray, stamp: int) -> None:
        ctl = self.ctl
        teaching = self._guidance_for(stamp)
        for t in teaching:
            try:
                apply_teaching(ctl, t.kind, t.value)  # as the in-process runner does
            except ValueError as exc:
                self.counters["rejected_teaching_messages"] += 1
                self.throttled.warning("teaching", f"teaching not applied: {exc}")
        if self._reset_pending:  # first reading after a clock reset: act, do not learn
            self._reset_pending = False
            y = ctl.step_no_learning(x)
        else:
            y = ctl.step(x)
        self._last_stamp = stamp
        self.counters["steps"] += 1
        self._step_walls.append(time.monotonic())
        answer = contract.vector_msg(y, self._motor_names(), stamp)
        self._last_answer = answer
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

    def _motor_names(self) -> list[str]:
        names = [n for n in self.cfg["motor_names"] if n]
        m = self.ctl.m
        return names if len(names) == m else [f"y{i}" for i in range(m)]

    def _sensors_rejected(self) -> bool:
        """Messages arrive but none is usable (wrong size, NaN, old stamps, ...)."""
        return time.monotonic() - self._arrival_wall <= self.cfg["sensor_timeout"]

    def _watchdog(self) -> None:
        if self.mode == "lockstep":
            self._try_lockstep()  # teaching wait may have expired
        else:
            self._take_sensors()  # keeps arrival and rejection current if the clock stops
        if self._stale or time.monotonic() - self._sensor_wall <= self.cfg["sensor_timeout"]:
            return
        self._stale = True
        self.counters["stale_events"] += 1
        why = (f"sensor messages rejected ({self._last_rejection})" if self._sensors_rejected()
               else "no sensor messages")
        if self.mode == "lockstep":
            # the bridge holds the physics until it gets an answer; a zero command
            # stamped like the last reading would be taken as that answer
            self.get_logger().warning(
                f"{why} for {self.cfg['sensor_timeout']} s: waiting for the bridge")
            return
        self.get_logger().warning(
            f"{why} for {self.cfg['sensor_timeout']} s: learning stopped, motors zeroed")
        stamp = self._sensor[1] if self._sensor else 0
        self.pub_motors.publish(contract.vector_msg(np.zeros(self.ctl.m),
                                                    self._motor_names(), stamp))
        if self.pub_commands is not None:
            self.pub_commands.publish(Float64MultiArray(data=[0.0] * self.ctl.m))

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
        status = DiagnosticStatus(name="homeokinetic", hardware_id=self.get_namespace())
        rejected = (self.counters["rejected_sensor_messages"] + self.counters["old_stamps"]
                    + self.counters["rejected_teaching_messages"])
        core = self.ctl.counters
        rejecting = self._stale and self._sensors_rejected()
        if rejecting:
            status.level = DiagnosticStatus.ERROR
            status.message = f"sensor messages rejected: {self._last_rejection}"
        elif self._stale:
            status.level, status.message = DiagnosticStatus.ERROR, "sensors stale"
        elif self._last_save_error:
            status.level = DiagnosticStatus.WARN
            status.message = f"state file save failing: {self._last_save_error}"
        elif self.watch.findings:
            status.level = DiagnosticStatus.WARN
            status.message = next(iter(self.watch.findings.values()))
        elif rejected or core.rejected_steps:
            status.level, status.message = DiagnosticStatus.WARN, "rejected inputs or steps"
        else:
            status.level, status.message = DiagnosticStatus.OK, "running"
        values = {**self.counters, "loop_rate_hz": f"{rate:.1f}",
                  "findings": " | ".join(self.watch.findings.values()),
                  "sensor_age_s": f"{now - self._sensor_wall:.3f}",
                  "stale": self._stale and not rejecting, "sensors_rejected": rejecting,
                  "last_rejection": self._last_rejection,
                  "last_save_error": self._last_save_error,
                  "rejected_steps": core.rejected_steps, "gamma": self.cfg["gamma"],
                  "learning_steps": self.ctl.t, "n_sensors": self.ctl.n,
                  "n_motors": self.ctl.m}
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
