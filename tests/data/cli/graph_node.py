#!/usr/bin/env python3
"""A fixed little graph for comparing `ros2` commands (ours and upstream ros2cli): node
/cli_probe publishing the same JointState on /cli_js and String on /cli_str at 10 Hz, a
hidden topic /_cli_hidden, a std_srvs/srv/SetBool service /cli_probe/set (answers
success = data, message 'set to <data>'), and a few parameters. Runs until stopped."""
import rclpy
from rclpy.node import Node
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from std_srvs.srv import SetBool


def main():
    rclpy.init()
    node = Node("cli_probe")
    node.declare_parameter("gain", 0.5)
    node.declare_parameter("label", "probe")
    node.declare_parameter("sizes", [1, 2, 3])
    node.declare_parameter("nested.inner.value", True)
    js = node.create_publisher(JointState, "/cli_js", 10)
    text = node.create_publisher(String, "/cli_str", 10)
    hidden = node.create_publisher(String, "/_cli_hidden", 10)
    msg = JointState(name=["a", "b", ""], position=[0.5, -1.25, 3.0], velocity=[],
                     effort=[1e-9, 2.0, 1e20])
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 5, 6, "base"

    def tick():
        js.publish(msg)
        text.publish(String(data="hello, world: 'quoted' \"too\""))
        hidden.publish(String(data="hidden"))

    def on_set(req, resp):
        resp.success, resp.message = req.data, f"set to {req.data}"
        return resp
    node.create_timer(0.1, tick)
    node.create_service(SetBool, "~/set", on_set)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, rclpy.executors.ExternalShutdownException):
        pass


if __name__ == "__main__":
    main()
