"""Real processes over real DDS for node tests.

Every test gets its own ROS_DOMAIN_ID (loopback only); nodes are started with
`ros2 run` as a user would, and stopped with SIGINT (then SIGKILL if needed).
The test side is an rclpy node on its own Context in the same domain. Every
wait is bounded in wall time.
"""
from __future__ import annotations

import itertools
import os
import signal
import subprocess
import time
from collections.abc import Callable
from pathlib import Path

import rclpy
from rclpy.executors import SingleThreadedExecutor

from gso_msgs_py.dds import use_loopback_profile

_counter = itertools.count()


DOMAINS = range(1, 101)  # ROS 2's safe domain ids on Linux (0 is everyone's default)
_claims: list = []  # the lock files this process holds, oldest first
HELD = 6  # a process keeps its last few domains (a test uses one or two)


def fresh_domain() -> int:
    """A domain id no other process of this user holds (parallel test workers, a second
    test run, a benchmark): claimed with a lock file, released by the kernel when this
    process ends, or here once it has claimed HELD newer ones."""
    import fcntl
    folder = Path(f"/tmp/gso-ros-domains-{os.getuid()}")
    folder.mkdir(exist_ok=True)
    start = (os.getpid() * 7 + next(_counter)) % len(DOMAINS)
    for k in range(len(DOMAINS)):
        domain = DOMAINS[(start + k) % len(DOMAINS)]
        if any(d == domain for d, _ in _claims):
            continue
        f = open(folder / f"{domain}.lock", "a")  # noqa: SIM115 - held while claimed
        try:
            fcntl.flock(f, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except OSError:
            f.close()
            continue
        _claims.append((domain, f))
        while len(_claims) > HELD:
            old, lock = _claims.pop(0)
            _stop_daemon(old)  # the CLI daemon our tests started there goes with the claim
            lock.close()
        return domain
    raise RuntimeError(f"every ROS domain in {DOMAINS} is held by another process")


def _stop_daemon(domain: int) -> None:
    """End the fallback CLI's daemon of `domain` (started by a `ros2` call of a test in
    it), so that the next holder of the domain starts its own."""
    try:
        from gso_ros2cli import daemon
    except ImportError:  # a real ros2cli: its daemon is its own
        return
    daemon.ask({"call": "stop"}, timeout=1.0, environ=ros_env(domain))


def ros_env(domain: int) -> dict:
    env = dict(os.environ)
    env["ROS_DOMAIN_ID"] = str(domain)
    env.pop("ROS_LOCALHOST_ONLY", None)
    use_loopback_profile(env)  # loopback only, as every entry point of the stack
    env["PYTHONUNBUFFERED"] = "1"
    return env


class NodeProcess:
    """`ros2 run pkg exe --ros-args ...` as a child process with its output in a file."""

    def __init__(self, domain: int, log_dir: Path, pkg: str, exe: str, params: dict | None = None,
                 extra: list[str] | None = None, name: str | None = None):
        # extra (e.g. --params-file) first: rcl lets the later argument win, and the
        # -p overrides must win over a parameter file
        args = ["ros2", "run", pkg, exe, "--ros-args", *(extra or [])]
        for key, value in (params or {}).items():
            args += ["-p", f"{key}:={format_value(value)}"]
        self.name = name or exe
        self.log_path = log_dir / f"{self.name}-{next(_counter)}.log"
        self.log = open(self.log_path, "w")  # noqa: SIM115 - closed in stop()
        self.proc = subprocess.Popen(args, env=ros_env(domain), stdout=self.log,
                                     stderr=subprocess.STDOUT, start_new_session=True)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def stop(self, sig=signal.SIGINT, timeout: float = 15.0) -> int:
        if self.proc.poll() is None:
            try:
                os.killpg(self.proc.pid, sig)
            except ProcessLookupError:
                pass
            try:
                self.proc.wait(timeout)
            except subprocess.TimeoutExpired:
                os.killpg(self.proc.pid, signal.SIGKILL)
                self.proc.wait(5)
        self.log.close()
        return self.proc.returncode

    def kill(self) -> int:
        return self.stop(signal.SIGKILL)

    def output(self) -> str:
        if not self.log.closed:
            self.log.flush()
        return self.log_path.read_text()


def diagnostics(msgs, name: str = "homeokinetic") -> dict:
    """The newest /diagnostics status of `name` as {key: value} (plus "_level",
    "_message"); {} when none has arrived."""
    for msg in reversed(msgs):
        for status in msg.status:
            if status.name == name:
                level = status.level
                level = int.from_bytes(level, "little") if isinstance(level, bytes) else int(level)
                return {"_level": level, "_message": status.message,
                        **{kv.key: kv.value for kv in status.values}}
    return {}


def format_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, (list, tuple)):  # strings quoted, or YAML may mix types
        return "[" + ",".join(f"'{v}'" if isinstance(v, str) else format_value(v)
                              for v in value) + "]"
    if isinstance(value, str):
        return value
    return repr(value)


class Probe:
    """The test's own node on its own context in the test's domain. A node under test
    can live on the same context (`host`), in this process: real DDS between it and the
    probe, no process start (for what is not about the process: parameters, stamps,
    answers). ros_args (e.g. ["-p", "kind:=motor_teacher"]) reach every hosted node."""

    def __init__(self, domain: int, name: str = "probe", ros_args: list[str] | None = None):
        self.context = rclpy.Context()
        rclpy.init(context=self.context, domain_id=domain,
                   args=["probe", "--ros-args", *ros_args] if ros_args else None)
        self.node = rclpy.create_node(name, context=self.context)
        self.executor = SingleThreadedExecutor(context=self.context)
        self.executor.add_node(self.node)
        self.hosted = []

    def host(self, factory):
        """factory(context) -> a node on this context, spun with the probe."""
        node = factory(self.context)
        self.hosted.append(node)
        self.executor.add_node(node)
        return node

    def spin_until(self, predicate: Callable[[], bool], timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def publish_until(self, pub, msg, predicate, timeout: float = 15.0) -> bool:
        """Publish msg again every 0.5 s until predicate() holds: the first messages
        after discovery can be lost before the other side has matched (best effort)."""
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            pub.publish(msg)
            if self.spin_until(predicate, 0.5):
                return True
        return False

    def call(self, srv_type, name: str, request, timeout: float = 10.0):
        client = self.node.create_client(srv_type, name)
        if not self.spin_until(client.service_is_ready, timeout):
            raise TimeoutError(f"service {name} not available within {timeout} s")
        future = client.call_async(request)
        if not self.spin_until(future.done, timeout):
            raise TimeoutError(f"service {name} did not answer within {timeout} s")
        self.node.destroy_client(client)
        return future.result()

    def set_parameter(self, node_name: str, name: str, value):
        from rcl_interfaces.srv import SetParameters
        from rclpy.parameter import Parameter
        req = SetParameters.Request(parameters=[Parameter(name, value=value).to_parameter_msg()])
        return self.call(SetParameters, f"/{node_name}/set_parameters", req).results[0]

    def get_parameter(self, node_name: str, name: str):
        from rcl_interfaces.srv import GetParameters
        from rclpy.parameter import parameter_value_to_python
        res = self.call(GetParameters, f"/{node_name}/get_parameters",
                        GetParameters.Request(names=[name]))
        return parameter_value_to_python(res.values[0])

    def close(self) -> None:
        self.executor.shutdown()
        for node in self.hosted:
            node.destroy_node()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)
