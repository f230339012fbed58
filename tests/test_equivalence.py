"""The architecture's promise: a lock-step run through the ROS node stack and an
in-process run with the same seed give the same trajectory, bit for bit - for
every kind of teacher (motor, sensor, cross-motor, reward)."""
from __future__ import annotations

import time

import numpy as np
import pytest
from conftest import REPO
from sensor_msgs.msg import JointState
from std_srvs.srv import SetBool

import gso_msgs_py as contract
from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario

STEPS = 600


def period_ns(scenario: str) -> int:
    """The bridge's control period of the scenario (the stamps are k * this)."""
    from gso_sim_bridge.robots import BRIDGE_DEFAULTS
    return round({**BRIDGE_DEFAULTS, **load_scenario(scenario).bridge}["control_period"] * 1e9)


# guidance_start 2.005 s: the gate (guidance.applies in the node, guidance.first_step in the
# runner) opens mid-run, between two steps (step 201 at 100 Hz, 101 at 50 Hz)
@pytest.mark.parametrize("scenario, physics, start", [
    ("spherical_distal", "mujoco", 2.005),  # sensor teacher
    ("twowheeled_motor_teaching", "mujoco", 2.005),  # motor teacher
    ("twowheeled_cross_motor", "mujoco", 2.005),  # cross-motor teacher
    ("spherical_reward_spin", "mujoco", 2.005),  # reward teacher, InvertMotorNStep, 50 Hz
    pytest.param("spherical_distal", "ode", 0.0, marks=pytest.mark.ode),
    pytest.param("twowheeled_cross_motor", "ode", 0.0, marks=pytest.mark.ode),
])
def test_lockstep_ros_run_equals_in_process_run_with_the_same_seed(ros, scenario, physics,
                                                                   start):
    params = str(REPO / "params" / f"{scenario}.yaml")
    teacher = load_scenario(scenario).teacher
    common = ["--params-file", params]
    node = ros.probe.node
    sub, received, keep = sensor_recorder(node)
    # controller and teacher first, so that no early sensor reading is missed
    # teaching_wait: how long a step waits for its teaching before the teacher counts as
    # absent (default 5 s; it was 1 s when a loaded plain-clone run once parted at step
    # 10, cause not captured); a loaded test machine gets more to stay deterministic
    ros.start("gso_controller", "homeokinetic",
              {"mode": "lockstep", "gamma": 0.05, "guidance_start": start,
               "teaching_wait": 20.0}, extra=common)
    ros.start("gso_controller", "teacher", {"mode": "lockstep"}, extra=common)
    listeners = 2 if teacher == "reward_teacher" else 3  # the reward teacher reads odom
    assert ros.probe.spin_until(lambda: node.count_subscribers("sensors") >= listeners, 30)
    if teacher == "cross_motor_teacher":  # it must hear y_0, or the teaching of step 1 is lost
        assert ros.probe.spin_until(lambda: node.count_subscribers("motors") >= 1, 30)
    ros.probe.spin_for(0.5)
    # paused until the probe hears the bridge too, so that it sees every step
    ros.start("gso_sim_bridge", "sim_bridge", {"mode": "lockstep", "seed": 3,
                                               "start_paused": True, "physics": physics},
              extra=common)
    assert ros.probe.spin_until(lambda: node.count_publishers("sensors") >= 1, 30)
    ros.probe.spin_for(0.5)
    assert ros.probe.call(SetBool, "/sim_bridge/pause", SetBool.Request(data=False)).success
    compare_with_in_process_run(scenario, teacher, sub, received, keep, ros.procs, physics,
                                start)


def sensor_recorder(node):
    received: dict[int, list[float]] = {}
    sub = node.create_subscription(JointState, "sensors", lambda m: None,
                                   contract.stream_qos("lockstep"))

    def keep(_sub, msg):
        received.setdefault(contract.stamp_ns(msg.header.stamp), list(msg.position))
    return sub, received, keep


def compare_with_in_process_run(scenario, teacher, sub, received, keep, procs,
                                physics="mujoco", start=0.0):
    period = period_ns(scenario)
    end = time.monotonic() + 120  # drain, not spin: the executor would eat the messages
    while len(received) < STEPS and time.monotonic() < end:
        if not contract.drain([sub], keep):
            time.sleep(0.002)
    # every step the probe saw is compared (a reading published before the probe
    # matched could be missed; the stack itself misses none)
    steps = sorted(stamp // period for stamp in received if stamp < STEPS * period)
    assert len(steps) > 0.95 * STEPS
    ros_x = np.array([received[k * period] for k in steps])

    sc = load_scenario(scenario).with_overrides(gamma=0.05, seed=3, physics=physics)
    sc.controller["guidance_start"] = start
    sc.duration, sc.measure_from = STEPS * period / 1e9, 0.0
    res = run(sc, dtype=np.float64)
    local = res.trajectory.x[steps]
    assert local.shape == ros_x.shape
    diff = [k for k, a, b in zip(steps, local, ros_x, strict=True) if not np.array_equal(a, b)]
    # (with what the nodes warned of - a teaching timeout, a clock reset - if the runs part)
    assert not diff, (diff[0], local[steps.index(diff[0])], ros_x[steps.index(diff[0])],
                      [line for p in procs for line in p.output().splitlines()
                       if "WARN" in line or "ERROR" in line][:20])
    assert np.ptp(ros_x, axis=0).max() > 0.01  # the run is not trivially still
    if teacher != "reward_teacher":  # teaching was applied in the run compared, from its start
        first = -(-round(start * 1e9) // period)
        assert np.isnan(res.trajectory.target[:first]).all()
        assert np.isfinite(res.trajectory.target[first + 1:]).all()


def test_the_one_process_stack_gives_the_same_trajectory(ros):
    """`ros2 run gso_experiments stack`: bridge, controller and teacher as three nodes in
    one process (the fast lock-step), the same nodes and the same numbers."""
    scenario, teacher = "spherical_distal", "sensor_teacher"
    node = ros.probe.node
    sub, received, keep = sensor_recorder(node)
    ros.start("gso_experiments", "stack", {"mode": "lockstep", "gamma": 0.05,
                                           "guidance_start": 0.0, "seed": 3,
                                           "start_paused": True},
              extra=["--params-file", str(REPO / "params" / f"{scenario}.yaml")])
    assert ros.probe.spin_until(lambda: node.count_publishers("sensors") >= 1, 30)
    assert ros.probe.spin_until(lambda: {"homeokinetic", "teacher", "sim_bridge"} <= set(
        node.get_node_names()), 30)
    ros.probe.spin_for(0.5)
    assert ros.probe.call(SetBool, "/sim_bridge/pause", SetBool.Request(data=False)).success
    compare_with_in_process_run(scenario, teacher, sub, received, keep, ros.procs)


def test_the_one_process_stack_runs_in_real_time_too(ros):
    """The README's stack command in the other mode: real time (rclpy's default executor,
    the controller taking its readings in its timer)."""
    from diagnostic_msgs.msg import DiagnosticArray
    from rosproc import diagnostics
    diags = []
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 50)
    proc = ros.start("gso_experiments", "stack", {"mode": "realtime"},
                     extra=["--params-file", str(REPO / "params" / "spherical_distal.yaml")])
    assert ros.probe.spin_until(
        lambda: int(diagnostics(diags).get("steps", 0)) > 200, 60), diagnostics(diags)
    d = diagnostics(diags)
    assert float(d["loop_rate_hz"]) > 50 and int(d["rejected_sensor_messages"]) == 0, d
    assert proc.alive()
