"""The architecture's promise: a lock-step run through the ROS node stack and an
in-process run with the same seed give the same trajectory, bit for bit."""
from __future__ import annotations

import time

import numpy as np
from conftest import REPO
from sensor_msgs.msg import JointState

import gso_msgs_py as contract
from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario

STEPS = 600


def test_lockstep_ros_run_equals_in_process_run_with_the_same_seed(ros):
    params = str(REPO / "params" / "spherical_distal.yaml")
    common = ["--params-file", params]
    node = ros.probe.node
    received: dict[int, list[float]] = {}
    sub = node.create_subscription(JointState, "sensors", lambda m: None,
                                   contract.stream_qos("lockstep"))

    def keep(_sub, msg):
        received.setdefault(contract.stamp_ns(msg.header.stamp), list(msg.position))
    # controller and teacher first, so that no early sensor reading is missed
    ros.start("gso_controller", "homeokinetic",
              {"mode": "lockstep", "gamma": 0.05, "guidance_start": 0.0}, extra=common)
    ros.start("gso_controller", "sensor_teacher", {"mode": "lockstep"}, extra=common)
    assert ros.probe.spin_until(lambda: node.count_subscribers("sensors") >= 3, 30)
    ros.probe.spin_for(0.5)
    ros.start("gso_sim_bridge", "sim_bridge", {"mode": "lockstep", "seed": 3}, extra=common)
    end = time.monotonic() + 120  # drain, not spin: the executor would eat the messages
    while len(received) < STEPS and time.monotonic() < end:
        if not contract.drain([sub], keep):
            time.sleep(0.002)
    # the probe may miss the first readings (published before it was discovered);
    # the stack itself does not: every step the probe saw is compared
    steps = sorted(stamp // 10_000_000 for stamp in received if stamp < STEPS * 10_000_000)
    assert len(steps) > 0.9 * STEPS
    ros_x = np.array([received[k * 10_000_000] for k in steps])

    sc = load_scenario("spherical_distal").with_overrides(gamma=0.05, seed=3)
    sc.controller["guidance_start"] = 0.0
    sc.duration = STEPS * 0.01
    local = run(sc, dtype=np.float64).trajectory.x[steps]
    assert local.shape == ros_x.shape
    diff = [k for k, a, b in zip(steps, local, ros_x, strict=True) if not np.array_equal(a, b)]
    assert not diff, (diff[0], local[steps.index(diff[0])], ros_x[steps.index(diff[0])])
    assert np.ptp(ros_x, axis=0).max() > 0.01  # the run is not trivially still
