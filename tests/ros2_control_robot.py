"""A robot as ros2_control presents one, for the tests: our MuJoCo TwoWheeled behind
joint_state_broadcaster's and forward_command_controller's interfaces.

- publishes /joint_states (sensor_msgs/JointState, reliable, 100 Hz on the wall clock):
  the two wheel joints among three others, in an order shuffled at every message
  (seeded), position (rad), velocity (rad/s, with the model's encoder noise), effort;
- obeys /forward_command_controller/commands (std_msgs/Float64MultiArray, reliable):
  wheel velocities in rad/s, left then right (the controller's joint order); a command
  of the wrong size or non-finite is ignored and counted;
- publishes its true base pose as nav_msgs/Odometry on /robot/odom (10 Hz), and
  its counters on /robot/stats (JointState: commands, ignored_commands).
Run: python tests/ros2_control_robot.py [--ros-args ...]
"""
import math
import sys

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from gso_msgs_py.node_main import run
from gso_sim_bridge.registry import make_robot

EXTRA = ("caster_swivel", "lidar_mount", "camera_tilt")
WHEELS = ("left_wheel_joint", "right_wheel_joint")
MAX_SPEED = 12.0  # rad/s


class Ros2ControlRobot(Node):
    def __init__(self):
        super().__init__("ros2_control_robot")
        self.robot = make_robot("twowheeled", seed=5)
        self.rng = np.random.default_rng(1)
        self.command = np.zeros(2)
        self.commands = self.ignored = 0
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)  # SystemDefaults
        self.pub_js = self.create_publisher(JointState, "/joint_states", qos)
        self.pub_odom = self.create_publisher(Odometry, "/robot/odom", 10)
        self.pub_stats = self.create_publisher(JointState, "/robot/stats", 10)
        self.create_subscription(Float64MultiArray, "/forward_command_controller/commands",
                                 self.on_command, qos)
        self.x = self.robot.reset()
        self.k = 0
        self.create_timer(0.01, self.tick)

    def on_command(self, msg: Float64MultiArray) -> None:
        cmd = np.array(msg.data, dtype=np.float64)
        if cmd.shape != (2,) or not np.all(np.isfinite(cmd)):
            self.ignored += 1
            return
        self.command = np.clip(cmd, -MAX_SPEED, MAX_SPEED)
        self.commands += 1

    def tick(self) -> None:
        self.x = self.robot.step(self.command / MAX_SPEED)  # noisy wheel speed / 12
        d = self.robot.data
        angle = [float(d.qpos[self.robot.model.joint(j).qposadr[0]])
                 for j in ("wheel_left", "wheel_right")]
        velocity = (self.x * MAX_SPEED).tolist()
        effort = [float(v) for v in d.actuator_force[:2]]
        joints = list(zip(WHEELS, angle, velocity, effort, strict=True))
        joints += [(name, 0.1 * i, 0.0, 0.0) for i, name in enumerate(EXTRA)]
        order = self.rng.permutation(len(joints))
        msg = JointState()
        msg.header.stamp = self.get_clock().now().to_msg()
        msg.name = [joints[i][0] for i in order]
        msg.position = [joints[i][1] for i in order]
        msg.velocity = [joints[i][2] for i in order]
        msg.effort = [joints[i][3] for i in order]
        self.pub_js.publish(msg)
        self.k += 1
        if self.k % 10 == 0:
            gt = self.robot.ground_truth()
            odom = Odometry()
            odom.header.stamp = msg.header.stamp
            odom.pose.pose.position.x, odom.pose.pose.position.y = map(float, gt.position[:2])
            odom.pose.pose.orientation.z = float(math.atan2(gt.rotation[1, 0], gt.rotation[0, 0]))
            self.pub_odom.publish(odom)
            self.pub_stats.publish(JointState(name=["commands", "ignored_commands"],
                                              position=[float(self.commands),
                                                        float(self.ignored)]))


def main() -> None:
    run(Ros2ControlRobot, args=sys.argv)  # the stack's own main: a stop signal sets a flag


if __name__ == "__main__":
    main()
