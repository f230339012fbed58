"""A real ros2_control-style robot (tests/ros2_control_robot.py: /joint_states with extra
joints in shuffled order, /forward_command_controller/commands as Float64MultiArray,
reliable) driven by the unchanged controller node through `robot.launch.yaml`:
parameters and remaps only, no relay node, no bridge."""
from __future__ import annotations

import math
import subprocess
import sys

import pytest
from conftest import REPO
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rosproc import diagnostics, ros_env
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from test_lab_faults import controller, exits_with_one_line, finish, launch


@pytest.mark.solo
@pytest.mark.slow
def test_the_controller_drives_a_ros2_control_robot_through_parameters_and_remaps(ros):
    node = ros.probe.node
    poses, commands, diags, stats = [], [], [], []
    node.create_subscription(Odometry, "/robot/odom", poses.append, 10)
    node.create_subscription(Float64MultiArray, "/forward_command_controller/commands",
                             commands.append, QoSProfile(depth=100,
                                                         reliability=ReliabilityPolicy.RELIABLE))
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 50)
    node.create_subscription(JointState, "/robot/stats", stats.append, 10)
    robot = subprocess.Popen([sys.executable, str(REPO / "tests" / "ros2_control_robot.py")],
                             env=ros_env(ros.domain), stdout=subprocess.PIPE,
                             stderr=subprocess.STDOUT, text=True, start_new_session=True)
    stack = launch(ros, "robot.launch.yaml", "gamma:=0.02")  # with the cross-motor teacher
    try:
        assert ros.probe.spin_until(lambda: len(commands) > 300, 60), "no commands"
        ros.probe.spin_for(8.0)  # let the behaviour grow from the encoder noise
        d = diagnostics(diags)
        assert d and int(d["rejected_sensor_messages"]) == 0, d
        assert int(d["steps"]) > 500, d
        # the commands are in the robot's units (rad/s), within its range, 2 per message
        assert all(len(c.data) == 2 and all(abs(v) <= 12.0 for v in c.data) for c in commands)
        assert max(abs(v) for c in commands[-200:] for v in c.data) > 0.5
        assert stats and stats[-1].position[0] > 500 and stats[-1].position[1] == 0
        # the robot moved: the path it drove or the turns it made (a robot that shuttles
        # back and forth may end where it started)
        path = [(p.pose.pose.position.x, p.pose.pose.position.y,
                 2 * math.atan2(p.pose.pose.orientation.z, p.pose.pose.orientation.w))
                for p in poses]
        steps = list(zip(path, path[1:], strict=False))
        moved = sum(math.hypot(b[0] - a[0], b[1] - a[1]) for a, b in steps)
        turned = sum(abs(math.remainder(b[2] - a[2], math.tau)) for a, b in steps)
        assert moved > 0.05 or turned > 0.2, (moved, turned)
        # a message without one of the controller's joints is rejected and counted
        pub = node.create_publisher(JointState, "/joint_states",
                                    QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE))
        bad = JointState(name=["left_wheel_joint", "lidar_mount"], position=[0.0, 0.0],
                         velocity=[1.0, 0.0], effort=[0.0, 0.0])

        def rejected() -> bool:
            d = diagnostics(diags)
            return bool(d) and int(d["rejected_sensor_messages"]) > 0
        assert ros.probe.publish_until(pub, bad, rejected, timeout=20)
        assert ros.probe.spin_until(lambda: "right_wheel_joint missing" in diagnostics(
            diags).get("last_rejection", ""), 5), diagnostics(diags)
    finally:
        out = finish(stack)
        robot_out = finish(robot)
    assert "Traceback" not in out, out
    assert "Traceback" not in robot_out, robot_out


@pytest.mark.light  # one process at a time, that exits at start
@pytest.mark.parametrize("params, reason", [
    ({"n_sensors": 2, "sensor_joints": ["a", "b", "c"]}, "sensor_joints names 3 joints"),
    ({"n_sensors": 2, "sensor_joints": ["a", "a"]}, "names a joint twice"),
    ({"n_sensors": 2, "sensor_scale": [1.0, 2.0, 3.0]}, "sensor_scale needs 1 or 2 values"),
    ({"n_sensors": 2, "sensor_scale": [0.0]}, "sensor_scale must not be 0"),
    ({"n_sensors": 2, "motor_scale": [1.0, 2.0, 3.0]}, "motor_scale needs 1 or 2 values"),
    ({"n_sensors": 2, "motor_interface": "float64_multi_array", "mode": "lockstep"},
     "use mode realtime"),
    ({"n_sensors": 2, "sensor_field": "acceleration"}, "sensor_field"),
])
def test_a_robot_interface_that_does_not_fit_is_one_clear_line_and_exit_2(ros, params, reason):
    rc, out = exits_with_one_line(controller(ros, params))
    assert rc == 2 and reason in out, out
