"""The realtime controller's sensor intake, in-process (its node and a probe on one
private Context, real DDS between them): which reading a step uses and what it says
about the others."""
from __future__ import annotations

import time

import numpy as np
import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor
from rosproc import fresh_domain
from sensor_msgs.msg import JointState

import gso_msgs_py as contract

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


class Rig:
    """A realtime controller (n_sensors 2, C = I: y = tanh(x) at first) and a probe that
    publishes sensor messages and records the motor commands."""

    def __init__(self, *args):
        from gso_controller.controller_node import HomeokineticNode
        self.ctx = rclpy.Context()
        rclpy.init(context=self.ctx, domain_id=fresh_domain(),
                   args=["x", "--ros-args", "-p", "n_sensors:=2", "-p", "sensor_timeout:=30.0",
                         *args])
        self.ctl = HomeokineticNode(context=self.ctx)
        self.probe = rclpy.create_node("probe", context=self.ctx)
        self.pub = self.probe.create_publisher(JointState, "sensors",
                                               contract.stream_qos("realtime"))
        self.motors = []
        self.probe.create_subscription(JointState, "motors", self.motors.append,
                                       contract.stream_qos("realtime"))
        self.ex = SingleThreadedExecutor(context=self.ctx)
        self.ex.add_node(self.ctl)
        self.ex.add_node(self.probe)
        assert self.spin_until(lambda: self.ctl.count_publishers("sensors") >= 1 and
                               self.probe.count_subscribers("sensors") >= 1, 10)
        self.spin_for(0.5)

    def spin_until(self, cond, timeout):
        end = time.monotonic() + timeout
        while time.monotonic() < end and not cond():
            self.ex.spin_once(timeout_sec=0.005)
        return cond()

    def spin_for(self, seconds):
        self.spin_until(lambda: False, seconds)

    def send(self, values, stamp_ns, names=("a", "b")):
        self.pub.publish(contract.vector_msg(values, names, stamp_ns))

    def answer(self, stamp_ns):
        for m in self.motors:
            if contract.stamp_ns(m.header.stamp) == stamp_ns:
                return np.array(m.position)
        return None

    def close(self):
        self.ex.shutdown()
        self.ctl.destroy_node()
        self.probe.destroy_node()
        rclpy.try_shutdown(context=self.ctx)


@pytest.fixture
def rig():
    r = Rig()
    yield r
    r.close()


def test_of_two_readings_with_one_stamp_the_first_is_used(rig):
    """(A copy with the robot's stamp and other values, sent right after the robot's
    reading, was used instead of it: the newest was taken.)"""
    impostor = rig.probe.create_publisher(JointState, "sensors",
                                          contract.stream_qos("realtime"))
    assert rig.spin_until(lambda: rig.ctl.count_publishers("sensors") == 2, 10)
    now = rig.ctl.get_clock().now().nanoseconds
    c0 = None
    for k in range(20):
        stamp = now + k * 10_000_000
        if k == 1:
            c0 = rig.ctl.ctl.C.copy()  # (the controller exists from the first reading on)
        rig.send([0.1, 0.2], stamp)  # the robot's
        impostor.publish(contract.vector_msg([0.9, -0.9], ("a", "b"), stamp))  # same stamp
        assert rig.spin_until(lambda s=stamp: rig.answer(s) is not None, 5)
        np.testing.assert_allclose(rig.answer(stamp), np.tanh([0.1, 0.2]), atol=0.05)
    assert rig.ctl.counters["duplicate_sensor_messages"] >= 20
    # which of the two is the robot's cannot be told: nothing is learned while they
    # disagree (665 impostor copies moved max abs C from 1.0 to 2.7), acted on all the same
    assert rig.ctl.counters["contested_readings"] >= 20
    assert np.array_equal(rig.ctl.ctl.C, c0) and rig.ctl.counters["steps"] >= 20, \
        rig.ctl.counters
    # the impostor gone, one publisher whose stamps repeat (a coarse clock): it learns
    rig.probe.destroy_publisher(impostor)
    assert rig.spin_until(lambda: rig.ctl.count_publishers("sensors") == 1, 10)
    for k in range(20, 40):
        stamp = now + k * 10_000_000
        rig.send([0.1 + 0.01 * k, 0.2], stamp)
        rig.send([0.1 + 0.01 * k + 1e-3, 0.2], stamp)
        assert rig.spin_until(lambda s=stamp: rig.answer(s) is not None, 5)
    assert not np.array_equal(rig.ctl.ctl.C, c0)


def test_an_unstamped_robot_is_stepped_on_arrival_time_and_said_once(rig):
    """(Stamps always 0: one step, then every message a 'duplicate', and /diagnostics
    said 'sensor messages rejected: ' with an empty reason.)"""
    for k in range(30):
        rig.send([0.1 * (k % 5), 0.2], 0)
        rig.spin_for(0.02)
    assert rig.ctl.counters["steps"] >= 20, rig.ctl.counters
    assert len({contract.stamp_ns(m.header.stamp) for m in rig.motors}) >= 20  # arrival times
    assert rig.ctl.counters["duplicate_sensor_messages"] == 0 and rig.ctl.readings.unstamped


def test_a_joint_named_twice_is_rejected_with_its_reason():
    r = Rig("-p", "sensor_joints:=['a', 'b']")
    try:
        now = r.ctl.get_clock().now().nanoseconds
        r.pub.publish(contract.vector_msg([0.1, 0.2, 0.3], ["a", "b", "a"], now))
        assert r.spin_until(lambda: r.ctl.counters["rejected_sensor_messages"] >= 1, 5)
        assert "joint name(s) a given twice" in r.ctl.readings.last_rejection
        assert r.ctl.counters["steps"] == 0
    finally:
        r.close()


def test_a_stream_that_starts_at_time_zero_is_used_as_stamped(rig):
    """(A simulation's first reading is stamped 0: it was taken for an unstamped robot
    and stamped with the wall clock, and every later reading was then 'older'.)"""
    for k in range(30):
        rig.send([0.1 * (k % 5), 0.2], k * 10_000_000)
        rig.spin_for(0.02)
    assert rig.ctl.counters["steps"] >= 20, rig.ctl.counters
    assert rig.ctl.counters["old_stamps"] == 0 and not rig.ctl.readings.unstamped
    assert rig.answer(0) is not None  # the first step answered with its own stamp
