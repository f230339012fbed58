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


class StopFlag:
    """Set by a stop signal (install it with on_stop), read by a loop: `is_set()`,
    `wait(timeout)`, `signals` (the ones that came). Takes no lock, as a signal handler must
    not: Python runs the handler in the main thread between two bytecodes - inside
    threading.Event.wait() too, while the Event's own lock is held - and an Event.set()
    there waits for that lock for ever (a launcher and a bag recorder were found deaf to
    every signal so, after one came at that moment)."""

    def __init__(self):
        self.signals: list[int] = []

    def __call__(self, signum, frame) -> None:
        self.signals.append(signum)

    def set(self) -> None:
        self.signals.append(0)

    def is_set(self) -> bool:
        return bool(self.signals)

    def wait(self, timeout: float) -> bool:
        """Sleep until set or `timeout` s have passed; whether it is set."""
        import time
        end = time.monotonic() + timeout
        while not self.signals and (left := end - time.monotonic()) > 0:
            time.sleep(min(left, 0.01))
        return bool(self.signals)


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
