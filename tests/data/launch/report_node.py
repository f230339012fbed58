#!/usr/bin/env python3
"""A node that says what its launcher gave it, as one line, then ends: its argv without
the ROS arguments, name, namespace, every parameter with its type, and where the
relative topic `chatter` resolves to (remaps). Used by record_launch.py (upstream) and
tests/test_launch_fallback.py (ours) on the same launch files."""
import json
import sys

import rclpy
from rclpy.node import Node
from rclpy.utilities import remove_ros_args

rclpy.init(args=sys.argv)
node = Node("report", automatically_declare_parameters_from_overrides=True)
params = {}
for name, p in sorted(node._parameters.items()):
    if name == "use_sim_time":
        continue
    value = p.value
    params[name] = [p.type_.name, list(value) if isinstance(value, (list, tuple)) or
                    type(value).__name__ == "array" else value]
print("REPORT " + json.dumps({
    "argv": remove_ros_args(sys.argv)[1:], "name": node.get_name(),
    "namespace": node.get_namespace(), "params": params,
    "chatter": node.resolve_topic_name("chatter")}, sort_keys=True), flush=True)
node.destroy_node()
rclpy.shutdown()
