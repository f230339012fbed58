"""Faults: the stack keeps working and loses nothing (real processes over DDS)."""
from __future__ import annotations

import os
import signal
import subprocess
import time

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rosproc import diagnostics, ros_env
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

import gso_msgs_py as contract


def controller(ros, n_sensors: int, params: dict):
    return ros.start("gso_controller", "homeokinetic", {"n_sensors": n_sensors, **params})


def watch(ros):
    node = ros.probe.node
    got = {"C": [], "diag": [], "sensors": [], "motors": []}
    node.create_subscription(Float64MultiArray, "/homeokinetic/C", got["C"].append,
                             contract.MONITOR_QOS)
    node.create_subscription(DiagnosticArray, "/diagnostics", got["diag"].append, 10)
    qos = contract.stream_qos("realtime")
    node.create_subscription(JointState, "sensors", got["sensors"].append, qos)
    node.create_subscription(JointState, "motors", got["motors"].append, qos)
    return got


@pytest.mark.solo
def test_bridge_restart_controller_goes_stale_keeps_its_state_and_resumes(ros):
    controller(ros, 3, {"mode": "realtime", "use_sim_time": True,
                                                 "sensor_timeout": 0.3})
    bridge = ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    got = watch(ros)
    assert ros.probe.spin_until(lambda: len(got["C"]) > 200, 60)
    bridge.kill()
    assert ros.probe.spin_until(lambda: diagnostics(got["diag"]).get("stale") == "True", 10)
    ros.probe.spin_for(0.5)
    c_stale = np.array(got["C"][-1].data)
    n = len(got["C"])
    ros.probe.spin_for(1.0)
    assert len(got["C"]) == n  # no learning while stale
    assert np.all(np.array(got["motors"][-1].position) == 0.0)  # motors zeroed
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    assert ros.probe.spin_until(lambda: len(got["C"]) > n + 100, 60)
    assert ros.probe.spin_until(lambda: diagnostics(got["diag"]).get("stale") == "False", 10)
    c_after = np.array(got["C"][n].data)  # first step after the restart
    assert np.all(np.isfinite(c_after)) and np.max(np.abs(c_after - c_stale)) < 0.05


def test_sigkilled_controller_continues_from_its_periodic_save(ros):
    state = ros.tmp / "state.npz"
    ctl = controller(ros, 2, {"mode": "realtime", "use_sim_time": True,
                                                       "state_file": str(state),
                                                       "save_period": 1.0})
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "twowheeled"})
    assert ros.probe.spin_until(state.exists, 60)
    ros.probe.spin_for(2.5)
    ctl.kill()
    with np.load(state) as d:  # a complete file (atomic writes), at most save_period old
        saved_t = int(d["state"][0])
    assert saved_t > 100
    again = ros.start("gso_controller", "homeokinetic", {"mode": "realtime",
                                                         "use_sim_time": True,
                                                         "state_file": str(state)})
    assert ros.probe.spin_until(lambda: f"(t = {saved_t} steps)" in again.output(), 30), \
        again.output()


def test_lockstep_teacher_death_costs_one_bounded_wait_and_guidance_resumes(ros):
    params = {"mode": "lockstep"}
    controller(ros, 3, {**params, "gamma": 0.05,
                                                 "wait_for_teaching": True,
                                                 "teaching_wait": 0.5})
    teacher = ros.start("gso_controller", "teacher", {**params, "kind": "motor_teacher",
                                                           "n_motors": 3})
    ros.start("gso_sim_bridge", "sim_bridge", {**params, "robot": "spherical"})
    got = watch(ros)
    guidance = []
    from std_msgs.msg import String
    ros.probe.node.create_subscription(String, "/homeokinetic/guidance", guidance.append,
                                       contract.LATCHED_QOS)
    # the teacher is in use (on a loaded machine it can start after hundreds of steps)
    assert ros.probe.spin_until(lambda: guidance and guidance[-1].data.startswith("motor"), 60)
    assert ros.probe.spin_until(lambda: len(got["C"]) > 300, 60)
    before = int(diagnostics(got["diag"]).get("teaching_timeouts", 0))
    teacher.kill()
    n = len(got["C"])
    assert ros.probe.spin_until(lambda: len(got["C"]) > n + 500, 30)  # not stalled
    timeouts = lambda: int(diagnostics(got["diag"]).get("teaching_timeouts", 0))  # noqa: E731
    assert ros.probe.spin_until(lambda: timeouts() >= before + 1, 5), diagnostics(got["diag"])
    settled = timeouts()
    ros.probe.spin_for(2.5)  # teacher still gone: no further waits (the cost is bounded)
    assert timeouts() == settled, (settled, diagnostics(got["diag"]))
    del guidance[:]
    ros.start("gso_controller", "teacher", {**params, "kind": "motor_teacher",
                                                 "n_motors": 3})
    assert ros.probe.spin_until(lambda: guidance and guidance[-1].data.startswith("motor"), 30)


@pytest.mark.solo
def test_garbage_flood_is_counted_and_the_loop_keeps_its_rate(ros):
    controller(ros, 3, {"mode": "realtime", "use_sim_time": True})
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    got = watch(ros)
    assert ros.probe.spin_until(lambda: len(got["C"]) > 100, 60)
    pub = ros.probe.node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
    teach = ros.probe.node.create_publisher(JointState, contract.MOTOR_TARGET,
                                            contract.TEACHING_QOS)
    bad = [[float("nan")] * 3, [float("inf"), 0.0, 0.0], [0.0] * 5, []]
    sent = 0
    end = time.monotonic() + 3.0
    while time.monotonic() < end:  # a few thousand messages per second, bounded in time
        for values in bad:
            pub.publish(contract.vector_msg(values, [], 0))
            teach.publish(contract.vector_msg(values, [], 0))
            sent += 1
        ros.probe.executor.spin_once(timeout_sec=0)
    assert sent > 2000
    ros.probe.spin_for(2.5)
    d = diagnostics(got["diag"])
    assert int(d["rejected_sensor_messages"]) > 100 and int(d["rejected_teaching_messages"]) > 100
    assert float(d["loop_rate_hz"]) > 50, d  # loose: shared machine
    assert np.all(np.isfinite(got["C"][-1].data))


def test_burst_of_parameter_changes_leaves_the_controller_consistent(ros):
    from test_lab_faults import hosted  # (in the test process: parameters, not processes)
    hosted(ros, {"n_sensors": 2, "mode": "realtime", "use_sim_time": True},
           {"robot": "twowheeled"})
    got = watch(ros)
    assert ros.probe.spin_until(lambda: len(got["C"]) > 50, 60)
    values = list(np.linspace(0.0, 0.5, 40)) + [-1.0, float("nan"), 0.123]
    results = [ros.probe.set_parameter("homeokinetic", "gamma", float(v)).successful
               for v in values]
    assert results == [True] * 40 + [False, False, True]
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.123
    n = len(got["C"])
    assert ros.probe.spin_until(lambda: len(got["C"]) > n + 50, 20)  # still running
    assert ros.probe.spin_until(lambda: diagnostics(got["diag"]).get("gamma") == "0.123", 10)


def test_controller_started_after_the_lockstep_bridge_is_picked_up(ros):
    ros.start("gso_sim_bridge", "sim_bridge", {"mode": "lockstep", "robot": "spherical"})
    got = watch(ros)
    ros.probe.spin_for(2.0)  # the bridge waits, re-publishing x_0
    controller(ros, 3, {"mode": "lockstep"})
    assert ros.probe.spin_until(lambda: len(got["C"]) > 200, 60)


def test_sigterm_of_a_launch_leaves_no_orphan_and_a_final_state_save(ros):
    state = ros.tmp / "final.npz"
    proc = subprocess.Popen(["ros2", "launch", "gso_experiments", "scenario.launch.yaml",
                             "scenario:=spherical_free", "mode:=lockstep",
                             f"state_file:={state}"],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    got = watch(ros)
    try:
        assert ros.probe.spin_until(lambda: len(got["C"]) > 200, 60)
        os.kill(proc.pid, signal.SIGTERM)  # the launcher only, as a service manager would
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert "shutdown: saved to" in out, out
    with np.load(state) as d:
        assert int(d["state"][0]) > 200
    for line in out.splitlines():
        if "process started with pid" in line:
            pid = int(line.split("pid [")[1].split("]")[0])
            try:
                os.kill(pid, 0)
                raise AssertionError(f"orphan {pid}")
            except ProcessLookupError:
                pass


def test_lockstep_bridge_restart_the_controller_waits_and_resumes_with_its_state(ros):
    controller(ros, 3, {"mode": "lockstep", "sensor_timeout": 0.3})
    bridge = ros.start("gso_sim_bridge", "sim_bridge", {"mode": "lockstep", "robot": "spherical"})
    got = watch(ros)
    lockstep_motors = []
    ros.probe.node.create_subscription(JointState, "motors", lockstep_motors.append,
                                       contract.stream_qos("lockstep"))
    assert ros.probe.spin_until(lambda: len(got["C"]) > 300, 60)
    bridge.kill()
    assert ros.probe.spin_until(lambda: diagnostics(got["diag"]).get("stale") == "True", 10)
    ros.probe.spin_for(0.5)  # (C sent before the stale report may still be in our reader)
    n_c, n_m = len(got["C"]), len(lockstep_motors)
    ros.probe.spin_for(1.0)
    assert len(got["C"]) == n_c  # waiting, not learning
    assert len(lockstep_motors) == n_m  # and no stamped command that could pass as an answer
    c_before = np.array(got["C"][-1].data)
    ros.start("gso_sim_bridge", "sim_bridge", {"mode": "lockstep", "robot": "spherical"})
    assert ros.probe.spin_until(lambda: len(got["C"]) > n_c + 300, 60)  # new run, t from 0
    c_after = np.array(got["C"][n_c].data)
    assert np.all(np.isfinite(c_after)) and np.max(np.abs(c_after - c_before)) < 0.05


def wait_output(ros, proc, text: str, timeout: float = 30) -> bool:
    return ros.probe.spin_until(lambda: text in proc.output(), timeout)


def test_a_size_mismatch_in_lockstep_is_said_once_loudly_in_both_logs(ros):
    """(`-p n_sensors:=2` on the 3-sensor robot in lock-step stalled for ever with only
    /diagnostics to say why.)"""
    ctl = controller(ros, 2, {"mode": "lockstep", "n_motors": 2})
    bridge = ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical",
                                                        "mode": "lockstep"})
    said = "sensor messages have 3 values, but n_sensors is 2"
    assert wait_output(ros, ctl, said), ctl.output()
    ros.probe.spin_for(3.0)  # the bridge republishes the state it waits on: said once
    assert ctl.output().count(said) == 1 and "[ERROR]" in ctl.output()
    # a controller of the right sensor size but the wrong motor size: the bridge says it
    ctl.stop()
    wrong_motors = controller(ros, 3, {"mode": "lockstep", "n_motors": 2})
    said = "motor commands have 2 values, but the spherical robot's motors are 3"
    assert wait_output(ros, bridge, said), bridge.output()
    ros.probe.spin_for(2.0)
    assert bridge.output().count(said) == 1
    wrong_motors.stop()


def test_a_second_stack_in_the_same_domain_is_said_once_loudly(ros):
    """(A second stack in one domain: both runs silently corrupt, 185 'time went back'
    resets.)"""
    first = ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    ctl = controller(ros, 3, {"mode": "realtime", "use_sim_time": True})
    second = ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    for proc in (first, second):
        assert wait_output(ros, proc, "2 nodes named /sim_bridge in ROS_DOMAIN_ID="), \
            proc.output()
    assert wait_output(ros, ctl, "2 publishers on /sensors, which only the robot"), \
        ctl.output()
    ros.probe.spin_for(2.5)
    assert ctl.output().count("2 publishers on /sensors") == 1
    assert first.output().count("2 nodes named /sim_bridge") == 1


def test_an_incompatible_qos_peer_is_said_once_and_shown_in_diagnostics(ros):
    """(A reliable reader of best-effort commands - a forward_command_controller - gets
    nothing, and only rclpy's warning said so; /diagnostics showed all well.)"""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    ctl = controller(ros, 3, {"mode": "realtime", "motor_interface": "float64_multi_array",
                              "command_reliability": "best_effort"})
    got = watch(ros)
    ros.probe.node.create_subscription(
        Float64MultiArray, "commands", lambda _m: None,
        QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
    said = "a subscription on commands has an incompatible QoS (RELIABILITY)"
    assert wait_output(ros, ctl, said), ctl.output()
    assert ros.probe.spin_until(
        lambda: said in diagnostics(got["diag"]).get("findings", ""), 10)
    assert ctl.output().count(said) == 1
