"""Shared test helpers: paths, per-test ROS domains, process handling."""
from __future__ import annotations

import os
import secrets
import signal
import subprocess
import sys
from pathlib import Path

import pytest
from processes import VAR, end_owned

from gso_msgs_py.dds import use_loopback_profile

use_loopback_profile()  # before the first DDS participant of the test process

# A run started in the background by a non-interactive shell (`make test &`, some CI
# runners) inherits SIGINT ignored; Python then keeps it ignored, and so does every
# process a test starts (an ignored signal stays ignored across exec): the Ctrl-C tests
# would test nothing. A handler (not an ignore) is reset to the default in children.
if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)

REPO = Path(__file__).resolve().parents[1]
LOCKS = "GSO_TEST_LOCKS"  # "token of the run that made them|folder" (see _machine_share)
REFERENCE = REPO / "tests" / "data" / "sox"  # the Sox reference traces (see its README)


@pytest.fixture
def reference_dir() -> Path:
    if not REFERENCE.is_dir():
        pytest.fail(f"reference traces not found at {REFERENCE}")
    return REFERENCE


class RosTest:
    """Per-test ROS world: own domain, a probe node, started processes stopped at the end."""

    def __init__(self, tmp_path: Path):
        from rosproc import Probe, fresh_domain
        self.domain = fresh_domain()
        self.tmp = tmp_path
        self.probe = Probe(self.domain)
        self.procs = []

    def start(self, pkg: str, exe: str, params: dict | None = None, **kw):
        from rosproc import NodeProcess
        proc = NodeProcess(self.domain, self.tmp, pkg, exe, params, **kw)
        self.procs.append(proc)
        return proc

    def host(self, *nodes):
        """Nodes under test in this process, beside a fresh probe on its context (real DDS
        between them, no process start): for what is not about the process - answers,
        stamps, parameters, diagnostics. Each of `nodes` is (name, cls, params): made as
        cls(context=...), its params given as `-p name:key:=value` (for that node only).
        Returns the node, or the nodes in order."""
        from rosproc import Probe, format_value
        args = []
        for name, _, params in nodes:
            for key, value in (params or {}).items():
                args += ["-p", f"{name}:{key}:={format_value(value)}"]
        self.probe.close()
        self.probe = Probe(self.domain, ros_args=args)
        made = [self.probe.host(lambda ctx, cls=cls: cls(context=ctx)) for _, cls, _ in nodes]
        return made[0] if len(made) == 1 else made

    def close(self):
        for p in self.procs:
            p.stop()
        self.probe.close()


@pytest.fixture
def ros(tmp_path):
    world = RosTest(tmp_path)
    try:
        yield world
    finally:
        world.close()


# the order of the kinds of test handed out (see below); "processes": every other test
ORDER = ("ray", "processes", "solo", "light")


@pytest.hookimpl(tryfirst=True)  # (before xdist reads the groups)
def pytest_collection_modifyitems(items):
    """Tests with real processes over DDS carry the marker `ros`:
    `pytest -m "not ros"` runs the rest (unit, physics, runner, sweeps) in seconds.
    Order for two workers (--dist loadgroup --no-loadscope-reorder hands out work units in
    this order, each worker holding up to three): the Ray module (the longest unit)
    first, then the tests with processes, a few light ones, the solo tests as one group,
    and the rest of the light ones - they run on the other worker while the solo tests
    run (a light test keeps one core busy at most - it computes in the test process, or
    waits for one child process at a time -, as a solo test must allow; with more than two
    workers they take turns). The light ones before the group (three per other worker)
    are what the workers last took before it: a test with processes in another worker's
    queue would wait for the whole group."""
    for item in items:
        if "ros" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.ros)
        if item.get_closest_marker("solo"):
            item.add_marker(pytest.mark.xdist_group("solo"))

    def rank(item) -> int:
        for marker in ("ray", "solo", "light"):
            if item.get_closest_marker(marker):
                return ORDER.index(marker)
        return ORDER.index("processes")
    items.sort(key=rank)  # (stable: the files' order within each rank)
    ranks = [rank(item) for item in items]
    solo_rank, light_rank = ORDER.index("solo"), ORDER.index("light")
    if solo_rank in ranks and light_rank in ranks:  # 3 light tests per other worker go first
        solo, light = ranks.index(solo_rank), ranks.index(light_rank)
        n = 3 * (_workers() - 1)
        ahead = items[light:light + n]
        del items[light:light + n]
        items[solo:solo] = ahead


def _workers() -> int:
    """Parallel workers of this run (xdist tells each worker; 2 = `make test`)."""
    return max(2, int(os.environ.get("PYTEST_XDIST_WORKER_COUNT", "2")))


_solo_locks: list = []  # the gate and the room while this worker runs its solo tests


@pytest.fixture(autouse=True)
def _machine_share(request):
    """Parallel workers (make test: pytest -n 2) share the machine, but a test marked
    `solo` (real-time rates, timing) runs alone: it closes a gate, so no worker starts a
    test, waits until the running ones are done, and runs. Two flock(2) locks of this
    run: the gate (solo: exclusive; others pass it shared) and the room (solo:
    exclusive, others shared while they run). Solo tests in a row keep both (the other
    worker would start a long test between two of them); released by the kernel if a
    worker dies."""
    import fcntl
    folder = os.environ.get(LOCKS, "").partition("|")[2]
    if not folder:
        yield
        return
    if request.node.get_closest_marker("light"):  # (one core at most: beside a solo test)
        if _workers() <= 2:
            yield
            return
        with open(os.path.join(folder, "bench"), "a") as bench:  # more: one at a time
            fcntl.flock(bench, fcntl.LOCK_EX)
            yield
        return
    solo = request.node.get_closest_marker("solo") is not None
    if solo:
        if not _solo_locks:
            for name in ("gate", "room"):
                f = open(os.path.join(folder, name), "a")  # noqa: SIM115 - closed in pytest_runtest_teardown
                fcntl.flock(f, fcntl.LOCK_EX)
                _solo_locks.append(f)
        yield
        return
    with open(os.path.join(folder, "gate"), "a") as gate, \
            open(os.path.join(folder, "room"), "a") as room:
        fcntl.flock(gate, fcntl.LOCK_SH)
        fcntl.flock(gate, fcntl.LOCK_UN)
        fcntl.flock(room, fcntl.LOCK_SH)
        try:
            yield
        finally:
            fcntl.flock(room, fcntl.LOCK_UN)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_teardown(item, nextitem):
    """After a solo test's own teardown (its processes ended): open the gate again unless
    the next test of this worker is solo too."""
    yield
    if _solo_locks and not (nextitem is not None and nextitem.get_closest_marker("solo")):
        while _solo_locks:
            _solo_locks.pop().close()  # (closing releases the lock)


def pytest_configure(config):
    """This run's token, inherited by every process it starts (a nested run's begins with
    its parent's), and the reaper that ends them when the run ends, however it ends."""
    parent = os.environ.get(VAR)
    token = (parent + "/" if parent else "") + f"{os.getpid()}-{secrets.token_hex(4)}"
    os.environ[VAR] = token
    # the machine share's locks: a run's own, its parallel workers use their parent's (a
    # run nested in a test has its own, or it would wait for the test that started it)
    creator, _, folder = os.environ.get(LOCKS, "").partition("|")
    if not (folder and creator == parent):
        import tempfile
        config._gso_locks = tempfile.mkdtemp(prefix="gso-test-locks-")
        os.environ[LOCKS] = f"{token}|{config._gso_locks}"
        # the ROS log files of everything the run starts (rcl's file per node, each
        # launch's folder) in a folder of the run's, not the user's ~/.ros/log (some 300
        # files a run); its workers write there too
        config._gso_ros_log = tempfile.mkdtemp(prefix="gso-test-ros-log-")
        os.environ["ROS_LOG_DIR"] = config._gso_ros_log
    config._gso_token = token
    config._gso_reaper = subprocess.Popen(
        [sys.executable, str(Path(__file__).with_name("processes.py")), str(os.getpid()),
         token], env={k: v for k, v in os.environ.items() if k != VAR},
        stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
        start_new_session=True)


def pytest_unconfigure(config):
    """What the tests left running (the CLI's daemons, a process a failed test did not
    stop) ends with the run; the reaper, with nothing left to do, ends itself."""
    token = getattr(config, "_gso_token", None)
    if token is None:
        return
    if getattr(config, "_gso_locks", None):
        import shutil
        shutil.rmtree(config._gso_locks, ignore_errors=True)
    left = end_owned(token)
    if left:
        print(f"\n[test run] ended {len(left)} process(es) the tests left: {left}",
              file=sys.stderr)
    logs = getattr(config, "_gso_ros_log", None)
    if logs:  # kept when a test failed: its nodes' and launches' logs are there
        import shutil
        if getattr(config, "_gso_failed", False):
            print(f"[test run] ROS logs of this run: {logs}", file=sys.stderr)
        else:
            shutil.rmtree(logs, ignore_errors=True)


def pytest_sessionfinish(session, exitstatus):
    session.config._gso_failed = exitstatus != 0
