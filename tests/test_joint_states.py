"""Reading a ros2_control /joint_states message by joint name (gso_msgs_py contract)."""
import math

import pytest
from rclpy.serialization import serialize_message
from sensor_msgs.msg import JointState

import gso_msgs_py as contract

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


def raw(names, position=None, velocity=None, effort=None, sec=3):
    msg = JointState(name=names, position=position or [], velocity=velocity or [],
                     effort=effort or [])
    msg.header.stamp.sec = sec
    return serialize_message(msg)


def test_joints_are_picked_by_name_in_the_controllers_order_from_any_field():
    data = raw(["lidar", "right", "left"], [0.1, 0.2, 0.3], [1.0, 2.0, 3.0], [7.0, 8.0, 9.0])
    x, stamp = contract.joints_from_raw(data, ["left", "right"], "velocity", "s")
    assert x.tolist() == [3.0, 2.0] and stamp == 3 * 10**9
    assert contract.joints_from_raw(data, ["right"], "effort", "s")[0].tolist() == [8.0]


@pytest.mark.parametrize("data, reason", [
    (raw(["left", "lidar"], [0.0, 0.0], [1.0, 0.0]), "right missing"),
    (raw(["left", "right"], [0.0, 0.0], [1.0]), "2 names but 1 velocity values"),
    (raw(["left", "right"], [0.0, 0.0], [1.0, math.nan]), "non-finite"),
    (b"\x00\x01\x00\x00garbage", "cannot deserialize"),
], ids=["joint missing", "short field", "nan", "garbage"])  # (CDR padding is not zeroed)
def test_a_joint_state_that_does_not_fit_is_refused_with_the_reason(data, reason):
    with pytest.raises(contract.BadMessage, match=reason):
        contract.joints_from_raw(data, ["left", "right"], "velocity", "sensor message")
