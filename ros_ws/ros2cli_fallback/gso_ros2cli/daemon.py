"""ros2 daemon start|stop|status, and the graph queries the other verbs ask it.

As ros2cli's daemon: one long-lived hidden node per ROS domain (and DDS profile) that
has discovered the whole graph long ago, so that `ros2 node list` & co. answer at once
and completely - a node of a one-shot command on a busy machine sees participants
trickle in for seconds and gives partial answers. The fallback's daemon answers over a
UNIX socket (one JSON request, one JSON answer); the verbs start it when it is not
running (unless --no-daemon) and use their own node for that first call.
"""

from __future__ import annotations

import fcntl
import json
import os
import socket
import subprocess
import sys
import tempfile
import time
import zlib

# Participants announce themselves every 0.25 s (gso_msgs_py/dds/loopback.xml): a new
# daemon has heard every running one after a few periods.
WARM_UP = 1.0  # s a new daemon discovers before its answers count as complete,
STABLE = 0.6  # and for this long its graph must not have changed (participants trickle in)
# s without a request, and the daemon ends (as ros2cli's: 2 h; GSO_ROS2CLI_DAEMON_IDLE sets it)
IDLE_TIMEOUT = float(os.environ.get("GSO_ROS2CLI_DAEMON_IDLE", 2 * 3600.0))


def socket_path(environ: dict | None = None) -> str:
    """One daemon per user, ROS domain and effective DDS policy: the policy every entry
    point applies (gso_msgs_py.dds), with the profile's resolved path - a command run
    with ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST exported finds the same daemon."""
    from pathlib import Path

    from gso_msgs_py.dds import use_loopback_profile
    env = dict(os.environ if environ is None else environ)
    use_loopback_profile(env)
    profile = env.get("FASTRTPS_DEFAULT_PROFILES_FILE") or env.get(
        "FASTDDS_DEFAULT_PROFILES_FILE", "")
    if profile:
        try:
            profile = str(Path(profile).resolve())
        except OSError:
            pass
    key = "|".join((env.get("ROS_DOMAIN_ID", ""), profile,
                    env.get("ROS_AUTOMATIC_DISCOVERY_RANGE", ""),
                    env.get("RMW_IMPLEMENTATION", "")))
    return os.path.join(tempfile.gettempdir(),
                        f"gso_ros2cli_daemon_{os.getuid()}_{zlib.crc32(key.encode()):08x}.sock")


def ask(request: dict, timeout: float = 2.0, environ: dict | None = None):
    """The daemon's answer (the daemon of `environ`'s domain and policy, default this
    process's), or None when no daemon answers."""
    try:
        with socket.socket(socket.AF_UNIX, socket.SOCK_STREAM) as s:
            s.settimeout(timeout)
            s.connect(socket_path(environ))
            s.sendall(json.dumps(request).encode() + b"\n")
            data = b""
            while not data.endswith(b"\n"):
                chunk = s.recv(65536)
                if not chunk:
                    break
                data += chunk
        return json.loads(data)
    except (OSError, ValueError):
        return None


def spawn() -> None:
    """Start a daemon in the background (detached: it outlives the command)."""
    subprocess.Popen([sys.executable, "-m", "gso_ros2cli.daemon"], stdin=subprocess.DEVNULL,
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                     start_new_session=True, cwd="/",
                     env={**os.environ, "PYTHONPATH": os.pathsep.join(
                         [os.path.dirname(os.path.dirname(__file__)),
                          os.environ.get("PYTHONPATH", "")])})


def graph(args, wait: float = 10.0):
    """The daemon's graph (a dict) if it may be used: starts one if none runs, and waits
    until it has discovered for WARM_UP s. None with --no-daemon or if it cannot start."""
    if getattr(args, "no_daemon", False):
        return None
    answer = ask({"call": "graph"})
    if answer is None:
        spawn()
    end = time.monotonic() + wait
    respawn = time.monotonic() + wait / 2  # (the first may have met one that was ending)
    while time.monotonic() < end:
        if answer is None and time.monotonic() > respawn:
            spawn()
            respawn = end
        if answer is not None and answer.get("uptime", 0) >= WARM_UP and \
                answer.get("stable_for", 0) >= STABLE:
            return answer
        time.sleep(0.2)
        answer = ask({"call": "graph"})
    return None


def main(args) -> int:
    if args.verb == "start":
        if ask({"call": "graph"}) is not None:
            print("The daemon is already running")
            return 0
        spawn()
        end = time.monotonic() + 10
        while time.monotonic() < end and ask({"call": "graph"}) is None:
            time.sleep(0.1)
        print("The daemon has been started")
        return 0
    if args.verb == "stop":
        if ask({"call": "stop"}) is None:
            print("The daemon is not running")
            return 0
        print("The daemon has been stopped")
        return 0
    running = ask({"call": "graph"}) is not None
    print("The daemon is running" if running else "The daemon is not running")
    return 0


def add_parser(sub) -> None:
    p = sub.add_parser("daemon", help="Various daemon related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    for verb in ("start", "stop", "status"):
        verbs.add_parser(verb)
    p.set_defaults(func=main)


def _listen(path: str) -> tuple[socket.socket, int]:
    """A listening socket bound at path (what was there removed) and its inode."""
    server = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    try:
        os.unlink(path)
    except FileNotFoundError:
        pass
    server.bind(path)
    server.listen(16)
    server.settimeout(0.02)
    return server, os.stat(path).st_ino


def serve() -> None:
    """The daemon: a hidden node that spins, and answers graph queries."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions

    from gso_msgs_py.dds import use_loopback_profile
    from gso_msgs_py.stops import StopFlag, on_stop
    path = socket_path()
    use_loopback_profile()
    # one daemon per domain: the one that holds the lock serves, any other leaves at once
    # (four commands at once spawned four, and all but one ran on unreachable)
    lock = open(path + ".lock", "a")  # noqa: SIM115 - held for the daemon's life
    # a daemon that is ending (stopped, idle) holds the lock a moment longer than its
    # socket: wait for it rather than leave the domain without a daemon
    deadline = time.monotonic() + 3.0
    while True:
        try:
            fcntl.flock(lock, fcntl.LOCK_EX | fcntl.LOCK_NB)
            break
        except OSError:
            if time.monotonic() > deadline or ask({"call": "graph"}, 0.5) is not None:
                return
            time.sleep(0.1)
    server, bound = _listen(path)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    on_stop(stop)
    node = rclpy.create_node(f"_ros2cli_daemon_{os.getpid()}", start_parameter_services=False)
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    started = changed = last_request = next_check = time.monotonic()
    seen = None
    try:
        while not stop.is_set() and time.monotonic() - last_request < IDLE_TIMEOUT:
            executor.spin_once(timeout_sec=0.02)
            if time.monotonic() >= next_check:  # is the socket still ours?
                next_check = time.monotonic() + 1.0
                try:
                    ours = os.stat(path).st_ino == bound
                except FileNotFoundError:  # deleted (a clean-up of /tmp): bind it again
                    server.close()
                    server, bound = _listen(path)
                    ours = True
                if not ours:  # another daemon serves the domain now (its lock deleted too)
                    break
            # hidden nodes (every command's own, other daemons) come and go with each
            # command: they do not make the graph unsettled, or commands in a row would
            # each wait STABLE s for the one before
            now_seen = (tuple(tuple(n) for n in node.get_node_names_and_namespaces()
                              if not n[0].startswith("_")),
                        len(node.get_topic_names_and_types()))
            if now_seen != seen:
                seen, changed = now_seen, time.monotonic()
            try:
                conn, _ = server.accept()
            except TimeoutError:
                continue
            last_request = time.monotonic()
            with conn:
                conn.settimeout(2.0)
                try:
                    request = json.loads(conn.makefile().readline() or "{}")
                except (OSError, ValueError):
                    continue
                if request.get("call") == "stop":
                    stop.set()
                    answer = {"stopped": True}
                else:
                    topics = node.get_topic_names_and_types()
                    answer = {
                        "uptime": time.monotonic() - started,
                        "stable_for": time.monotonic() - changed,
                        "nodes": node.get_node_names_and_namespaces(),
                        "topics": topics,
                        "services": node.get_service_names_and_types(),
                        "subscribers": {t: node.count_subscribers(t)  # (bag play, list -v)
                                        for t, _ in topics},
                        "publishers": {t: node.count_publishers(t) for t, _ in topics}}
                try:
                    conn.sendall(json.dumps(answer).encode() + b"\n")
                except OSError:
                    pass
    finally:
        server.close()
        try:
            if os.stat(path).st_ino == bound:  # (never another daemon's socket)
                os.unlink(path)
        except FileNotFoundError:
            pass
        lock.close()  # (the lock goes with it)
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()


if __name__ == "__main__":
    serve()
