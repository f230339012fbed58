"""Shared test helpers: paths, per-test ROS domains, process handling."""
from __future__ import annotations

import os
from pathlib import Path

import pytest

from gso_msgs_py.dds import use_loopback_profile

use_loopback_profile()  # before the first DDS participant of the test process

REPO = Path(__file__).resolve().parents[1]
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


def pytest_collection_modifyitems(items):
    """Tests with real processes over DDS carry the marker `ros`:
    `pytest -m "not ros"` runs the rest (unit, physics, runner, sweeps) in seconds."""
    for item in items:
        if "ros" in getattr(item, "fixturenames", ()):
            item.add_marker(pytest.mark.ros)


def pytest_sessionfinish(session, exitstatus):
    """The `ros2` fallback's daemons (one per test domain) end with the test session."""
    import signal as _signal
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes()
        except OSError:
            continue
        if b"gso_ros2cli.daemon" in cmd:
            try:
                os.kill(int(d.name), _signal.SIGTERM)
            except OSError:
                pass
