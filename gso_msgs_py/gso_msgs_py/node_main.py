"""The one `main()` of every node: init, spin, clean shutdown on Ctrl-C or
SIGTERM, and an invalid start configuration reported in one line (exit 2)."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions


def _interrupt(signum, frame):
    raise KeyboardInterrupt


def run(factory: Callable[[], object], args=None) -> None:
    # our own handlers instead of rclpy's: rclpy's would shut the context down
    # first, and destroy_node() (where the controller saves its state and says
    # so) must still have a working context. SIGTERM (launchers, kill) = Ctrl-C.
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _interrupt)
    signal.signal(signal.SIGTERM, _interrupt)
    node = None
    code = 0
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok():
            # bounded waits: a node without timers would otherwise sit in the C wait
            # and never run the Python signal handler
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    except ValueError as exc:  # invalid parameters at start
        print(f"[ERROR] {exc}", file=sys.stderr)
        code = 2
    finally:
        if node is not None:
            node.destroy_node()
        rclpy.try_shutdown()
    if code:
        sys.exit(code)
