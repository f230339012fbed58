"""sim_bridge over real DDS: hosted in the test process beside the probe for what it
publishes and answers, a real process for its start-up error (its signals, restarts and
launch: test_faults.py, test_lab_faults.py)."""
from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from nav_msgs.msg import Odometry
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool, Trigger

import gso_msgs_py as contract


def host_bridge(ros, params: dict):
    """The bridge node in the test process (ros.probe spins it): what it publishes and
    answers, not its process (that: the start-up error below, test_faults.py)."""
    from gso_sim_bridge.bridge_node import SimBridge
    return ros.host(("sim_bridge", SimBridge, params))


def diag_values(msgs, name):
    for msg in reversed(msgs):
        for status in msg.status:
            if status.name == name:
                return {kv.key: kv.value for kv in status.values}
    return None


def test_bridge_publishes_sensors_odometry_and_clock_in_realtime(ros):
    host_bridge(ros, {"robot": "twowheeled", "seed": 1})
    got = {"sensors": [], "odom": [], "clock": []}
    qos = contract.stream_qos("realtime")
    ros.probe.node.create_subscription(JointState, "sensors", got["sensors"].append, qos)
    ros.probe.node.create_subscription(Odometry, "odom", got["odom"].append, qos)
    ros.probe.node.create_subscription(Clock, "/clock", got["clock"].append, 10)
    assert ros.probe.spin_until(lambda: all(len(v) > 50 for v in got.values()), 20)
    s = got["sensors"][-1]
    assert list(s.name) == ["wheel_left_speed", "wheel_right_speed"]
    assert len(s.position) == 2 and all(math.isfinite(v) for v in s.position)
    assert got["odom"][-1].child_frame_id == "base_link"
    stamps = [contract.stamp_ns(m.header.stamp) for m in got["sensors"]]
    assert all(b - a == 10_000_000 for a, b in zip(stamps, stamps[1:], strict=False)
               if b > a)  # best effort may drop, but sim time advances by whole periods
    assert stamps == sorted(stamps)


class LockstepDriver:
    """The test acts as the controller: answers each sensor message of the
    bridge with a motor command stamped like it."""

    def __init__(self, ros, command, n_motors):
        self.ros, self.command, self.m = ros, command, n_motors
        self.sensors: list[tuple[int, list[float]]] = []
        qos = contract.stream_qos("lockstep")
        self.pub = ros.probe.node.create_publisher(JointState, "motors", qos)
        ros.probe.node.create_subscription(JointState, "sensors", self.on_sensors, qos)
        self.answered = set()

    def on_sensors(self, msg):
        stamp = contract.stamp_ns(msg.header.stamp)
        if self.sensors and stamp < self.sensors[-1][0]:
            self.answered.clear()  # (the bridge was reset: its time starts again)
        if stamp in self.answered:
            return
        self.answered.add(stamp)
        k = len(self.sensors)
        self.sensors.append((stamp, list(msg.position)))
        self.pub.publish(contract.vector_msg(self.command(k), ["a"] * self.m, stamp))


def lockstep_run(ros, seed, steps=300):
    """A fresh bridge (host() replaces the probe and what it hosts) driven for `steps`."""
    host_bridge(ros, {"robot": "spherical", "mode": "lockstep", "seed": seed})
    drv = LockstepDriver(ros, lambda k: [math.sin(0.05 * k), math.cos(0.03 * k), 0.5], 3)
    assert ros.probe.spin_until(lambda: len(drv.sensors) >= steps, 60), len(drv.sensors)
    return drv.sensors[:steps]


def test_lockstep_same_seed_and_commands_give_identical_sensor_streams(ros):
    first = lockstep_run(ros, seed=5)
    second = lockstep_run(ros, seed=5)
    assert [s for s, _ in first] == [k * 10_000_000 for k in range(len(first))]
    assert first == second
    np.testing.assert_array_less(0.01, np.ptp(np.array([v for _, v in first]), axis=0))


def test_lockstep_bad_motor_messages_are_counted_and_do_not_stop_it(ros):
    host_bridge(ros, {"robot": "spherical", "mode": "lockstep"})
    qos = contract.stream_qos("lockstep")
    pub = ros.probe.node.create_publisher(JointState, "motors", qos)
    sensors, diags = [], []
    ros.probe.node.create_subscription(JointState, "sensors", sensors.append, qos)
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    assert ros.probe.spin_until(lambda: sensors and pub.get_subscription_count() > 0, 20)
    ros.probe.spin_for(0.5)  # let the bridge's reader match ours too
    stamp = contract.stamp_ns(sensors[-1].header.stamp)
    for bad in ([float("nan"), 0.0, 0.0], [0.0, 0.0], [], [float("inf")] * 3):
        pub.publish(contract.vector_msg(bad, [], stamp))
    ros.probe.spin_for(0.5)
    for k in range(20):  # and it carries on with good ones
        pub.publish(contract.vector_msg([0.1, 0.2, 0.3], [], stamp + k * 10_000_000))
        assert ros.probe.spin_until(
            lambda k=k: contract.stamp_ns(sensors[-1].header.stamp) == stamp + (k + 1) * 10**7,
            10)

    def counted():
        v = diag_values(diags, "sim_bridge")
        return v is not None and v["rejected_motor_messages"] == "4"
    assert ros.probe.spin_until(counted, 5), diag_values(diags, "sim_bridge")


def test_lockstep_pause_step_and_resume_repeat_no_state(ros):
    """The controller's answer that comes while the bridge is paused is kept: `~/step` and
    the resume go on with it. (Resuming published the current state again, so a bag
    recorded across a pause held one reading twice: the demo's, at its gamma change.)"""
    host_bridge(ros, {"robot": "spherical", "mode": "lockstep", "lockstep_timeout": 2.0})
    drv = LockstepDriver(ros, lambda k: [0.3, -0.2, 0.5], 3)
    seen = []
    ros.probe.node.create_subscription(
        JointState, "sensors", lambda m: seen.append(contract.stamp_ns(m.header.stamp)),
        contract.stream_qos("lockstep"))
    assert ros.probe.spin_until(lambda: len(drv.sensors) >= 30, 30)
    assert ros.probe.call(SetBool, "/sim_bridge/pause", SetBool.Request(data=True)).success
    ros.probe.spin_for(0.5)
    first = len(seen)
    ros.probe.spin_for(0.5)
    assert len(seen) == first  # paused: no state, not even a repeated one
    assert ros.probe.call(Trigger, "/sim_bridge/step", Trigger.Request()).success
    assert ros.probe.spin_until(lambda: len(seen) == first + 1, 5)
    ros.probe.spin_for(0.3)
    assert ros.probe.call(SetBool, "/sim_bridge/pause", SetBool.Request(data=False)).success
    assert ros.probe.spin_until(lambda: len(seen) >= first + 30, 30)
    after = seen[first - 1:]
    assert all(b - a == 10_000_000 for a, b in zip(after, after[1:], strict=False)), after[:8]


def test_lockstep_without_answer_republishes_instead_of_deadlocking(ros):
    host_bridge(ros, {"robot": "spherical", "mode": "lockstep", "lockstep_timeout": 0.2})
    sensors = []
    ros.probe.node.create_subscription(JointState, "sensors", sensors.append,
                                       contract.stream_qos("lockstep"))
    assert ros.probe.spin_until(lambda: len(sensors) >= 3, 20)
    assert {contract.stamp_ns(m.header.stamp) for m in sensors} == {0}


def test_services_pause_step_and_reset(ros):
    host_bridge(ros, {"robot": "twowheeled", "real_time_factor": 5.0})
    sensors = []
    ros.probe.node.create_subscription(JointState, "sensors", sensors.append,
                                       contract.stream_qos("realtime"))
    assert ros.probe.spin_until(lambda: len(sensors) > 10, 20)
    assert ros.probe.call(SetBool, "/sim_bridge/pause", SetBool.Request(data=True)).success
    ros.probe.spin_for(0.3)
    before = contract.stamp_ns(sensors[-1].header.stamp)
    ros.probe.spin_for(0.5)
    assert contract.stamp_ns(sensors[-1].header.stamp) == before  # paused: time stands
    res = ros.probe.call(Trigger, "/sim_bridge/step", Trigger.Request())
    assert res.success
    assert ros.probe.spin_until(
        lambda: contract.stamp_ns(sensors[-1].header.stamp) == before + 10_000_000, 5)
    assert ros.probe.call(Trigger, "/sim_bridge/reset", Trigger.Request()).success
    assert ros.probe.spin_until(lambda: contract.stamp_ns(sensors[-1].header.stamp) == 0, 5)


def test_invalid_bridge_parameters_are_refused_with_a_reason(ros):
    host_bridge(ros, {"robot": "spherical"})
    assert ros.probe.spin_until(
        lambda: ros.probe.node.count_publishers("sensors") > 0, 20)
    res = ros.probe.set_parameter("sim_bridge", "real_time_factor", -2.0)
    assert not res.successful and res.reason
    res = ros.probe.set_parameter("sim_bridge", "real_time_factor", "fast")
    assert not res.successful
    res = ros.probe.set_parameter("sim_bridge", "robot", "twowheeled")
    assert not res.successful and "read-only" in res.reason
    assert ros.probe.set_parameter("sim_bridge", "real_time_factor", 2.0).successful


@pytest.mark.light  # one process at a time, that exits at start
def test_bridge_with_an_invalid_start_parameter_exits_with_a_clear_error(ros):
    proc = ros.start("gso_sim_bridge", "sim_bridge", {"robot": "hexapod"})
    proc.proc.wait(30)
    assert proc.proc.returncode != 0
    assert "robot must be one of" in proc.output()


def test_markers_show_the_arena_latched_and_the_robot_as_it_moves(ros):
    """visualization_msgs/MarkerArray for Foxglove or RViz: ~/arena (walls and obstacles,
    latched: a viewer started later gets it) and ~/markers (robot shapes and body axes)."""
    from visualization_msgs.msg import Marker, MarkerArray
    host_bridge(ros, {"robot": "twowheeled", "arena": "cluttered", "seed": 1})
    pub = ros.probe.node.create_publisher(JointState, "motors", contract.stream_qos("realtime"))
    ros.probe.spin_for(1.0)  # the arena is latched: subscribing late still gets it
    arena, robot = [], []
    ros.probe.node.create_subscription(MarkerArray, "/sim_bridge/arena", arena.append,
                                       contract.LATCHED_QOS)
    ros.probe.node.create_subscription(MarkerArray, "/sim_bridge/markers", robot.append, 10)
    drive = contract.vector_msg([0.8, 0.8], ["l", "r"], 0)

    def moved() -> float:
        if not robot:
            return 0.0
        start, now = ({m.ns: m.pose.position.x for m in r.markers} for r in (robot[0], robot[-1]))
        return now.get("body", 0.0) - start.get("body", 0.0)
    # drive until it has gone 0.3 m (about 3 s; a loaded machine's realtime bridge once
    # made 0.16 m in 3 s), at most 30 s
    end = ros.probe.node.get_clock().now().nanoseconds + 30_000_000_000
    while ros.probe.node.get_clock().now().nanoseconds < end and moved() <= 0.3:
        pub.publish(drive)
        ros.probe.spin_for(0.05)
    assert arena and len(robot) > 5
    walls = arena[-1].markers
    assert len(walls) == 4 + 12 and all(m.type == Marker.CUBE for m in walls)
    assert all(m.header.frame_id == "odom" and m.scale.z == 0.5 for m in walls)
    shapes = {m.ns: m for m in robot[-1].markers}
    assert {"body", "body_cap_a", "body_cap_b", "wheel_left", "wheel_right",
            "body_axes"} <= set(shapes)
    assert shapes["wheel_left"].type == Marker.SPHERE and shapes["wheel_left"].scale.x == 0.5
    assert shapes["body"].type == Marker.CYLINDER
    assert moved() > 0.3  # it drove forward


@pytest.mark.light  # one child process
def test_a_mujoco_bridge_loads_no_numba():
    """numba (and llvmlite) are ODE's per-step calls and the controller's kernel: a MuJoCo
    bridge has no use for them, and loading them cost 0.5 s of CPU at every start."""
    import sys
    res = subprocess.run([sys.executable, "-c", "import sys, gso_sim_bridge.bridge_node; "
                          "print(sorted(m for m in ('numba', 'llvmlite') if m in sys.modules))"],
                         capture_output=True, text=True, timeout=60)
    assert res.stdout.strip() == "[]", res.stdout + res.stderr


@pytest.mark.parametrize("choice", ["pause", "reset"])
def test_a_diverged_world_is_said_and_paused_or_reset_as_chosen(ros, choice):
    """Within the allowed ranges a world can still explode (a 20 ms step, motor_power 1000,
    bang-bang motors: the ball at 100+ m/s within steps; an ODE step of 1 s put it at 5e6 m
    with every value finite, and the bridge published it). Found at the step it happens,
    never published; pause (until ~/reset) or reset, in the log and /diagnostics."""
    host_bridge(ros, {"robot": "spherical", "mode": "lockstep", "control_period": 0.02,
                      "physics_substeps": 1, "motor_power": 1000.0, "pendular_range": 0.4,
                      "on_divergence": choice})
    drv = LockstepDriver(ros, lambda k: [1.0, -1.0, 1.0] if (k // 3) % 2 else
                         [-1.0, 1.0, -1.0], 3)
    diags = []
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)

    def status():
        for msg in reversed(diags):
            for s in msg.status:
                if s.name == "sim_bridge":
                    return s
        return None
    assert ros.probe.spin_until(lambda: status() is not None and int(
        {kv.key: kv.value for kv in status().values}["divergences"]) >= 1, 30), \
        len(drv.sensors)
    s = status()
    assert s.level == DiagnosticStatus.ERROR, s
    assert "world diverged" in s.message and choice in s.message, s.message
    assert all(max(abs(v) for v in x) < 100 for _, x in drv.sensors)  # none published
    n = len(drv.sensors)
    ros.probe.spin_for(1.5)
    if choice == "pause":  # nothing more until ~/reset
        assert len(drv.sensors) <= n + 1, (n, len(drv.sensors))
        client = ros.probe.node.create_client(Trigger, "/sim_bridge/reset")
        assert client.wait_for_service(timeout_sec=10)
        fut = client.call_async(Trigger.Request())
        assert ros.probe.spin_until(lambda: fut.done(), 10) and fut.result().success
    else:  # started again at once: the steps go on (and it diverges again, counted)
        assert len(drv.sensors) > n + 20, (n, len(drv.sensors))


def test_a_paused_bridge_answers_every_step_call_of_many_in_flight(ros):
    """(1000 ~/step calls, 20 in flight: ~8 answered a second, the rest waiting for their
    retries: the services' request queue was rclpy's default, 10 deep.) Every call of
    400, 40 in flight, is answered, each with its own step."""
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical", "mode": "lockstep",
                                               "start_paused": True})
    client = ros.probe.node.create_client(Trigger, "/sim_bridge/step",
                                          qos_profile=contract.SERVICE_QOS)
    assert client.wait_for_service(timeout_sec=30)
    # (one call first: a request sent before the answer's way back is matched is lost
    # in DDS, whatever the queue - the caller's first calls then hang for good)
    first = client.call_async(Trigger.Request())
    assert ros.probe.spin_until(first.done, 30)
    answers, pending, sent = [first.result().message], [], 1
    while len(answers) < 400:
        while sent < 400 and len(pending) < 40:
            pending.append(client.call_async(Trigger.Request()))
            sent += 1
        assert ros.probe.spin_until(lambda p=pending: any(f.done() for f in p), 30), \
            f"{len(answers)} answered, then none for 30 s"
        done = [f for f in pending if f.done()]
        answers += [f.result().message for f in done]
        pending = [f for f in pending if f not in done]
    assert sorted(answers) == sorted(f"stepped to {k / 100:.3f} s" for k in range(1, 401))
