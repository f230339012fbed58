"""The signals that stop a program of the stack, and the one way they are taken (no ROS
import: the CLI loads this before it knows whether it needs rclpy). Ctrl-C, SIGTERM (a
launcher, a service manager, `kill`, a CI time limit) and SIGHUP (the terminal closed)
all mean "stop cleanly": finish the save, the bag, the run in flight."""

from __future__ import annotations

import os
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


def die_with(parent: int, signum: int = signal.SIGTERM) -> None:
    """In a child (a preexec_fn, a pool initializer): `signum` comes when `parent` ends,
    however it ends - SIGKILL too (Linux PR_SET_PDEATHSIG; elsewhere nothing). A parent
    already gone ends the child at once. SIGTERM lets a launcher or a recorder stop what
    it runs cleanly; SIGKILL suits a worker with nothing to save."""
    try:
        import ctypes
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(1, int(signum), 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    except (OSError, AttributeError):
        return
    if os.getppid() != parent:  # the parent died before the line above
        os._exit(1)


def dies_with_me(signum: int = signal.SIGTERM) -> Callable[[], None]:
    """A preexec_fn for subprocess.Popen: the child gets `signum` when this process ends."""
    me = os.getpid()
    return lambda: die_with(me, signum)
