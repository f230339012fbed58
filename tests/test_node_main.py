"""The process side every node shares (gso_msgs_py.node_main.run), in a real process: a
shutdown that hangs is bounded and says where it hung."""
from __future__ import annotations

import signal
import subprocess
import sys

import pytest
from rosproc import fresh_domain, ros_env

pytestmark = pytest.mark.light  # one child process, mostly asleep

HANGING_NODE = """
import time
from rclpy.node import Node
from gso_msgs_py import node_main

node_main.SHUTDOWN_LIMIT_S = 1.0  # (the mechanism of the default 10 s, quicker)

class Hangs(Node):
    def __init__(self):
        super().__init__("hangs")
        self.create_timer(0.05, self.once)
        self.said = False

    def once(self):
        if not self.said:
            print("spinning", flush=True)
            self.said = True

    def destroy_node(self):
        print("destroying", flush=True)
        time.sleep(600)  # (a shutdown stuck somewhere)

node_main.run(Hangs)
"""


def test_a_shutdown_that_hangs_ends_within_the_limit_with_every_threads_stack():
    p = subprocess.Popen([sys.executable, "-c", HANGING_NODE], env=ros_env(fresh_domain()),
                         stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    try:
        assert p.stdout.readline().strip() == "spinning"
        p.send_signal(signal.SIGINT)
        assert p.stdout.readline().strip() == "destroying"
        p.send_signal(signal.SIGTERM)  # (only sets the stop flag again: no way out)
        code = p.wait(timeout=60)  # bounded; before: hung for good
        err = p.stderr.read()
    finally:
        p.kill()
        p.wait()
    assert code == 1, err
    assert "Timeout" in err and "in destroy_node" in err, err
    assert "Timeout (0:00:01)" in err  # (the limit in force at the stop)
