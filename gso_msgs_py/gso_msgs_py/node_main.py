"""The one `main()` of every node: init, spin, clean shutdown on Ctrl-C,
SIGTERM or SIGHUP (a closed terminal), and an invalid start configuration
reported in one line (exit 2); a node with nothing to do says so (exit 0)."""

from __future__ import annotations

import faulthandler
import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.impl.implementation_singleton import rclpy_implementation as _impl
from rclpy.signals import SignalHandlerOptions

from .dds import use_loopback_profile
from .node_params import NothingToRun, StartupError, params_files
from .stops import StopFlag, on_stop

_RCLError = _impl.RCLError


EXECUTORS = ("single_threaded", "events")
SHUTDOWN_LIMIT_S = 8.0  # a whole shutdown (final save, teardown, exit) takes well under 1 s;
# 3 s seen with both cores busy. Launch sends SIGTERM 5 s after its SIGINT (only a flag here)
# and SIGKILL 5 s after that: the stack must be written before.


def bound_shutdown(limit_s: float | None = None) -> None:
    """From now on the process has `limit_s` (default SHUTDOWN_LIMIT_S) seconds to end:
    past them, the stack of every
    thread is written to stderr and the process exits with code 1 (faulthandler's watchdog
    thread: it works while the main thread is blocked in C, where no Python signal handler
    runs). A shutdown that hangs somewhere in rcl or DDS would otherwise ignore the stop
    signals that follow (they only set the stop flag) until a launcher's SIGKILL, and
    leave no trace of where it hung."""
    try:
        faulthandler.dump_traceback_later(SHUTDOWN_LIMIT_S if limit_s is None else limit_s,
                                          exit=True)
    except (ValueError, OSError, AttributeError):  # stderr closed or not a file
        pass


def make_executor(kind: str):
    """rclpy's SingleThreadedExecutor, or its EventsExecutor (C++: no wait set rebuilt
    in Python at every message; a lock-step run is faster with it, docs/benchmarks.md).
    Not for a real-time controller: the EventsExecutor takes the messages of a
    subscription in a `TakenByTheNode` group itself, which that group exists to prevent."""
    if kind not in EXECUTORS:
        raise StartupError(f"executor must be one of {', '.join(EXECUTORS)}, got {kind!r}")
    if kind == "events":
        from rclpy.experimental import EventsExecutor
        return EventsExecutor()
    return SingleThreadedExecutor()


def by_mode(nodes: list) -> str:
    """The executor for these nodes: events if every one runs in lock-step (the
    measured gain: docs/benchmarks.md), else rclpy's default."""
    return "events" if all(getattr(n, "mode", "") == "lockstep" for n in nodes) \
        else "single_threaded"


def check_params_files(args) -> None:
    """StartupError (one line) for a --params-file that rcl could not use: missing,
    unreadable, binary, anchors or aliases, nested too deep, not a mapping of node names
    (rcl's own refusal is a traceback)."""
    from .params_yaml import ParamsFileError, load_params_text
    for path in params_files(args):
        try:
            with open(path, "rb") as f:
                raw = f.read(1 << 24)
            doc = load_params_text(raw.decode("utf-8"))
        except OSError as exc:
            raise StartupError(f"--params-file {path}: {exc.strerror}") from None
        except UnicodeDecodeError:
            raise StartupError(f"--params-file {path}: not a text (YAML) file") from None
        except ParamsFileError as exc:
            raise StartupError(f"--params-file {path}: {exc}") from None
        if not isinstance(doc, dict) or not all(isinstance(v, dict) for v in doc.values()):
            raise StartupError(f"--params-file {path}: not a ROS parameter file (expected "
                               f"'<node>: {{ros__parameters: {{...}}}}')")


def checked_args(args=None):
    """args (default sys.argv) after check_params_files; a bad one: one line, exit 2."""
    try:
        check_params_files(args)
    except StartupError as exc:
        print(f"[ERROR] {exc}", file=sys.stderr)
        sys.exit(2)
    return args


def run(factory: Callable[[], object], args=None,
        executor_kind: str | Callable[[list], str] = by_mode) -> None:
    """Build the node (or the list of nodes) factory() returns, spin it until a stop
    signal, destroy it. executor_kind: see make_executor, or a function of the built
    nodes that names it (default: by_mode). The main of a process: once the stop has
    come, the process has SHUTDOWN_LIMIT_S to end (bound_shutdown), interpreter exit
    included."""
    # our own handlers instead of rclpy's: rclpy's would shut the context down
    # first, and destroy_node() (where the controller saves its state and says
    # so) must still have a working context. SIGTERM (launchers, kill) and SIGHUP
    # (the terminal closed) = Ctrl-C.
    use_loopback_profile()
    checked_args(args)
    try:
        rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    except _RCLError as exc:  # (a bad --ros-args: rcl's reason, one line)
        why = str(exc).split(", at /")[0].removeprefix("failed to initialize rcl: ")
        print(f"[ERROR] --ros-args: {why}", file=sys.stderr)
        sys.exit(2)
    # Ctrl-C and friends set a flag the spin loop checks every 0.1 s. Never an exception:
    # one raised in the middle of the executor's own code leaves rclpy objects half-made
    # ("Exception ignored in Future.__del__ ... no attribute '_exception'"), and one raised
    # while the node is still being built would skip its final save (a controller that has
    # just loaded its state). A stop asked for during construction takes effect once the
    # node is complete.
    stop = StopFlag()
    on_stop(stop)
    nodes, executor = [], None
    try:
        try:
            built = factory()
            nodes = list(built) if isinstance(built, (list, tuple)) else [built]
            executor = make_executor(executor_kind(nodes) if callable(executor_kind)
                                     else executor_kind)
        except StartupError as exc:  # only the construction: one clear line, exit 2
            print(f"[ERROR] {exc}", file=sys.stderr)
            sys.exit(2)
        except NothingToRun as exc:  # (exit 0: a launch file reports a clean finish)
            print(f"[INFO] {exc}", file=sys.stderr)
            return
        for node in nodes:
            executor.add_node(node)
        while rclpy.ok() and not stop.is_set():
            # bounded waits: a node without timers would otherwise sit in the C wait
            # and never run the Python signal handler
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        bound_shutdown()
        for node in reversed(nodes):
            node.destroy_node()  # (the controller saves its state here)
        if executor is not None:
            # before the context goes: an executor collected after it reports
            # "Exception ignored in Executor.__del__ ... InvalidHandle"
            executor.shutdown()
        rclpy.try_shutdown()


def release_freed_memory() -> None:
    """Give the heap's free pages back to the system (glibc's malloc_trim). After a burst
    of very large messages (refused, or taken and dropped) the allocator keeps the freed
    space: the node's resident memory would stay tens of MB above its baseline. A no-op
    where the C library has no malloc_trim."""
    import ctypes
    try:
        ctypes.CDLL(None).malloc_trim(0)
    except (OSError, AttributeError):
        pass
