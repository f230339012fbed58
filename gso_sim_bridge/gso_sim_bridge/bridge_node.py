"""`ros2 run gso_sim_bridge sim_bridge`: the simulated robot (MuJoCo or ODE) as a ROS 2 node.

A thin shell around `robots.Robot`: publishes `sensors`, `odom` and `/clock`
(state before the clock tick of the same time), applies `motors`.

- realtime: physics at wall-clock pace x real_time_factor; the newest motor
  command is held, and decays to zero once older than `motor_timeout`.
- lockstep: publish x_t, wait for the motor command stamped t, apply, step,
  publish x_{t+1}. If no answer comes within `lockstep_timeout` (wall time),
  x_t is published again (a lost message never deadlocks the loop).
  While paused, the answer to x_t is kept: `~/step` and the resume go on with it
  (no state is published twice).
"""

from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import Point
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger
from visualization_msgs.msg import Marker, MarkerArray

import gso_msgs_py as contract
from gso_msgs_py.diagnostics import ERROR, OK, WARN, publish_status
from gso_msgs_py.graph_watch import GraphWatch
from gso_msgs_py.node_main import run
from gso_msgs_py.node_params import StartupError, check_overrides, declare

from . import scene
from .bridge_params import PARAMS
from .errors import OdeUnavailable, PhysicsDiverged
from .registry import robot_from_params


class SimBridge(Node):
    def __init__(self, strict_params: bool = True, **kwargs):
        super().__init__("sim_bridge", **kwargs)
        cfg = declare(self, PARAMS, apply=self._on_param_change)
        if strict_params:  # (see HomeokineticNode)
            check_overrides(self)
        self.cfg = cfg
        try:
            self.robot = robot_from_params(cfg)
        except (ValueError, OdeUnavailable) as exc:
            raise StartupError(str(exc)) from None
        self.period_ns = round(cfg["control_period"] * contract.NS_PER_S)
        self.mode = cfg["mode"]
        qos = contract.stream_qos(self.mode)
        self.watch = GraphWatch(self, {contract.MOTORS: "the controller"})
        self.pub_sensors = self.create_publisher(
            JointState, contract.SENSORS, qos, event_callbacks=self.watch.events("sensors", True))
        self.pub_odom = self.create_publisher(Odometry, contract.ODOM, qos)
        self.pub_clock = (self.create_publisher(ClockMsg, contract.CLOCK, 10)
                          if cfg["publish_clock"] else None)
        self.pub_diag = self.create_publisher(DiagnosticArray, "/diagnostics", 10)
        self.pub_markers = self.create_publisher(MarkerArray, "~/markers", 10)
        self.pub_arena = self.create_publisher(MarkerArray, "~/arena", contract.LATCHED_QOS)
        self._next_marker_ns = 0
        self.create_subscription(JointState, contract.MOTORS, self._on_motors, qos,
                                 event_callbacks=self.watch.events("motors", False))
        self.create_service(Trigger, "~/reset", self._srv_reset,
                            qos_profile=contract.SERVICE_QOS)
        self.create_service(SetBool, "~/pause", self._srv_pause,
                            qos_profile=contract.SERVICE_QOS)
        self.create_service(Trigger, "~/step", self._srv_step,
                            qos_profile=contract.SERVICE_QOS)

        self.steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.throttled = contract.Throttled(self.get_logger())
        self.paused = bool(cfg["start_paused"])
        self.counters = {"steps": 0, "rejected_motor_messages": 0, "republished": 0,
                         "stale_motor_periods": 0, "divergences": 0}
        self.divergence = ""  # the last divergence, until ~/reset
        self._motor = np.zeros(self.robot.m)
        self._motor_wall = -1e9  # wall time of the newest motor command
        self._held = None  # lock-step: the answer to the current state that came while paused
        self._wall_start = time.monotonic()
        self._x = self.robot.reset()
        self.pub_arena.publish(self._marker_array(self.robot.shapes(True), []))
        self._publish_state()
        self._last_publish_wall = time.monotonic()
        if self.mode == "realtime":
            self._timer = self.create_timer(self._tick_period(), self._realtime_tick,
                                            clock=self.steady)
        else:
            self.create_timer(min(0.05, cfg["lockstep_timeout"] / 2), self._lockstep_watchdog,
                              clock=self.steady)
        self.create_timer(1.0, self._publish_diagnostics, clock=self.steady)
        self.get_logger().info(
            f"{cfg['robot']} ({cfg['physics']}) in arena '{cfg['arena']}', mode {self.mode}, "
            f"sensors {list(self.robot.sensor_names)}, motors {list(self.robot.motor_names)}")

    # ----------------------------------------------------------- stepping
    @property
    def sim_ns(self) -> int:
        return self.robot.steps * self.period_ns

    def _tick_period(self) -> float:
        return self.cfg["control_period"] / self.cfg["real_time_factor"]

    def _duration_reached(self) -> bool:
        d = self.cfg["duration"]
        return d > 0 and self.sim_ns >= round(d * contract.NS_PER_S)

    def _advance(self, y: np.ndarray) -> None:
        try:
            self._x = self.robot.step(y)
        except PhysicsDiverged as exc:  # its state is not published: pause or start again
            self._diverged(str(exc))
            return
        self.counters["steps"] += 1
        self._publish_state()
        if self._duration_reached() and not self.paused:
            self.paused = True
            self.get_logger().info(f"duration {self.cfg['duration']} s reached: paused")

    def _diverged(self, why: str) -> None:
        self.counters["divergences"] += 1
        if self.cfg["on_divergence"] == "reset":
            self.divergence = f"{why}; reset (on_divergence: reset)"
            self.get_logger().error(self.divergence)
            self._restart()
        else:
            self.divergence = f"{why}; paused until ~/reset (on_divergence: pause)"
            self.get_logger().error(self.divergence)
            self.paused = True

    def _publish_state(self) -> None:
        """Sensors and odometry of the current state, then the clock tick."""
        ns = self.sim_ns
        self.pub_sensors.publish(contract.vector_msg(self._x, self.robot.sensor_names, ns))
        if self.pub_odom.get_subscription_count():  # (a reward teacher, a recorder, RViz)
            self.pub_odom.publish(self._odometry(ns))
        if self.pub_clock is not None and self.pub_clock.get_subscription_count():
            self.pub_clock.publish(ClockMsg(clock=contract.time_from_ns(ns)))
        if ns >= self._next_marker_ns and self.pub_markers.get_subscription_count():
            self._next_marker_ns = ns + round(self.cfg["marker_period"] * contract.NS_PER_S)
            self.pub_markers.publish(self._marker_array(self.robot.shapes(False),
                                                        self.robot.body_axes(), ns))
        self._last_publish_wall = time.monotonic()

    def _marker_array(self, shapes, axes, ns: int = 0) -> MarkerArray:
        """Shapes and axis arrows as markers in the odometry frame (the world)."""
        kinds = {"sphere": Marker.SPHERE, "box": Marker.CUBE, "cylinder": Marker.CYLINDER}
        stamp = contract.time_from_ns(ns)
        out = []
        drawn = [part for sh in shapes for part in scene.split_capsule(sh)]
        for i, sh in enumerate(drawn):
            mk = Marker(type=kinds[sh.kind], action=Marker.ADD, id=i, ns=sh.name)
            mk.header.frame_id, mk.header.stamp = self.cfg["odom_frame"], stamp
            p, q = mk.pose.position, mk.pose.orientation
            p.x, p.y, p.z = sh.position
            q.w, q.x, q.y, q.z = sh.quaternion
            mk.scale.x, mk.scale.y, mk.scale.z = sh.scale
            mk.color.r, mk.color.g, mk.color.b, mk.color.a = sh.rgba
            out.append(mk)
        for i, (start, end, rgba) in enumerate(axes):
            mk = Marker(type=Marker.ARROW, action=Marker.ADD, id=i, ns="body_axes")
            mk.header.frame_id, mk.header.stamp = self.cfg["odom_frame"], stamp
            mk.points = [Point(x=start[0], y=start[1], z=start[2]),
                         Point(x=end[0], y=end[1], z=end[2])]
            mk.pose.orientation.w = 1.0
            mk.scale.x, mk.scale.y, mk.scale.z = 0.04, 0.08, 0.1  # shaft, head diameter, head
            mk.color.r, mk.color.g, mk.color.b, mk.color.a = rgba
            out.append(mk)
        return MarkerArray(markers=out)

    def _odometry(self, ns: int) -> Odometry:
        quat, lin_b, ang_b = self.robot.odometry()  # the numbers the runner's teachers get
        msg = Odometry()
        msg.header.stamp = contract.time_from_ns(ns)
        msg.header.frame_id = self.cfg["odom_frame"]
        msg.child_frame_id = self.cfg["base_frame"]
        p, q = msg.pose.pose.position, msg.pose.pose.orientation
        p.x, p.y, p.z = self.robot.body_views.xpos.tolist()
        q.w, q.x, q.y, q.z = quat
        lin, ang = msg.twist.twist.linear, msg.twist.twist.angular  # child (body) frame
        lin.x, lin.y, lin.z = lin_b
        ang.x, ang.y, ang.z = ang_b
        return msg

    def _realtime_tick(self) -> None:
        if self.paused:
            return
        age = time.monotonic() - self._motor_wall
        if age > self.cfg["motor_timeout"]:
            self._motor *= 0.9  # stale command: decay to zero (time constant ~10 periods)
            self.counters["stale_motor_periods"] += 1
        self._advance(self._motor)

    def _lockstep_watchdog(self) -> None:
        if self.paused:
            return
        if time.monotonic() - self._last_publish_wall > self.cfg["lockstep_timeout"]:
            self.counters["republished"] += 1
            self._publish_state()  # lost or late answer: ask again

    # ----------------------------------------------------------- inputs
    def _on_motors(self, msg: JointState) -> None:
        try:
            y = contract.vector_from_msg(msg, self.robot.m, "motor command")
        except contract.BadMessage as exc:
            self.watch.refused(exc, "motor", lambda got, expected: (
                f"motor commands have {got} values, but the {self.cfg['robot']} robot's "
                f"motors are {expected}: every one is refused. Start the controller with "
                f"n_motors:={expected} (and n_sensors:={self.robot.n})"))
            self.counters["rejected_motor_messages"] += 1
            self.throttled.warning("motor", f"dropped: {exc}")
            return
        if self.mode == "realtime":
            self._motor = y
            self._motor_wall = time.monotonic()
            return
        if contract.stamp_ns(msg.header.stamp) != self.sim_ns:
            return  # an answer to an older state (e.g. after a re-publish)
        if self.paused:
            self._held = y  # used by ~/step or on resume: no need to ask for it again
            return
        self._advance(y)

    def _on_param_change(self, changes: dict) -> None:
        """Applied after rclpy has stored the change (self.cfg is already updated)."""
        if "real_time_factor" in changes and self.mode == "realtime":
            self._timer.cancel()
            self.destroy_timer(self._timer)
            self._timer = self.create_timer(self._tick_period(), self._realtime_tick,
                                            clock=self.steady)

    # ----------------------------------------------------------- services
    def _restart(self) -> None:
        """The robot back at its start, with the seed; what was held for the old state
        dropped; the new state published."""
        self._x = self.robot.reset(seed=self.cfg["seed"])
        self._motor[:] = 0.0
        self._held = None
        self._publish_state()

    def _srv_reset(self, request, response):
        self.divergence = ""
        self._restart()
        response.success, response.message = True, f"reset with seed {self.cfg['seed']}"
        return response

    def _srv_pause(self, request, response):
        was, self.paused = self.paused, bool(request.data)
        if was and not self.paused and self.mode == "lockstep":
            held, self._held = self._held, None
            if held is not None:
                self._advance(held)  # the answer that came while paused
            else:
                self._last_publish_wall = 0.0  # none came (or was lost): ask again at once
        response.success, response.message = True, "paused" if self.paused else "running"
        return response

    def _srv_step(self, request, response):
        if not self.paused:
            response.success, response.message = False, "single step needs the bridge paused"
            return response
        held, self._held = self._held, None  # lock-step: the controller's answer, if it came
        self._advance(self._motor if held is None else held)
        response.success, response.message = True, f"stepped to {self.sim_ns / 1e9:.3f} s"
        return response

    def _publish_diagnostics(self) -> None:
        self.watch.check()
        wall = time.monotonic() - self._wall_start
        values = {**self.counters, "sim_time": f"{self.sim_ns / 1e9:.3f}",
                  "real_time_factor_achieved": f"{self.sim_ns / 1e9 / max(wall, 1e-9):.2f}"}
        publish_status(self, self.pub_diag, "sim_bridge",
                       f"{self.cfg['robot']} ({self.cfg['physics']})",
                       ERROR if self.divergence else
                       WARN if self.counters["rejected_motor_messages"] else OK,
                       self.divergence or ("paused" if self.paused else f"running ({self.mode})"),
                       values,
                       self.watch)


def main(args=None) -> None:
    run(SimBridge, args)


if __name__ == "__main__":
    main()
