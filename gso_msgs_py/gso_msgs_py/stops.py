"""The signals that stop a program of the stack, and the one way they are taken (no ROS
import: the CLI loads this before it knows whether it needs rclpy). Ctrl-C, SIGTERM (a
launcher, a service manager, `kill`, a CI time limit) and SIGHUP (the terminal closed)
all mean "stop cleanly": finish the save, the bag, the run in flight."""

from __future__ import annotations

import signal
from collections.abc import Callable

STOP_SIGNALS = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)


def on_stop(handler: Callable) -> dict:
    """Install `handler(signum, frame)` for every stop signal; returns the handlers it
    replaced (signal -> handler), to put back."""
    return {sig: signal.signal(sig, handler) for sig in STOP_SIGNALS}


def raise_interrupt(signum, frame):
    """A stop signal as Ctrl-C: KeyboardInterrupt where the program is."""
    raise KeyboardInterrupt
