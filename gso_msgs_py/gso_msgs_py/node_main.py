"""The one `main()` of every node: init, spin, clean shutdown on Ctrl-C,
SIGTERM or SIGHUP (a closed terminal), and an invalid start configuration
reported in one line (exit 2)."""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.signals import SignalHandlerOptions

from .dds import use_loopback_profile
from .node_params import StartupError

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


class _Stop:
    """Ctrl-C and friends set a flag; the spin loop checks it every 0.1 s. Never an
    exception: one raised in the middle of the executor's own code leaves rclpy objects
    half-made ("Exception ignored in Future.__del__ ... no attribute '_exception'"), and
    one raised while the node is still being built would skip its final save (a
    controller that has just loaded its state). A stop asked for during construction
    takes effect once the node is complete."""

    def __init__(self):
        self.requested = False

    def __call__(self, signum, frame):
        self.requested = True


def run(factory: Callable[[], object], args=None) -> None:
    # our own handlers instead of rclpy's: rclpy's would shut the context down
    # first, and destroy_node() (where the controller saves its state and says
    # so) must still have a working context. SIGTERM (launchers, kill) and SIGHUP
    # (the terminal closed) = Ctrl-C.
    use_loopback_profile()
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = _Stop()
    for sig in STOP_SIGNALS:
        signal.signal(sig, stop)
    node = executor = None
    try:
        try:
            node = factory()
        except StartupError as exc:  # only the construction: one clear line, exit 2
            print(f"[ERROR] {exc}", file=sys.stderr)
            sys.exit(2)
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok() and not stop.requested:
            # bounded waits: a node without timers would otherwise sit in the C wait
            # and never run the Python signal handler
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            node.destroy_node()  # (the controller saves its state here)
        if executor is not None:
            # before the context goes: an executor collected after it reports
            # "Exception ignored in Executor.__del__ ... InvalidHandle"
            executor.shutdown()
        rclpy.try_shutdown()
