"""A test run owns what it starts and nothing else: ended by SIGTERM (a CI time limit,
`timeout`) or SIGKILL in the middle, none of its processes - nodes, the CLI's daemon, a
process that ignores SIGTERM in a session of its own - is left; a process of someone
else's that looks like ours is not touched."""
from __future__ import annotations

import os
import signal
import subprocess
import sys
import time

import pytest
from conftest import REPO
from processes import VAR, owned, start_time


def nested_run(tmp_path):
    env = dict(os.environ, GSO_STRAY_OUT=str(tmp_path))
    proc = subprocess.Popen([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                             str(REPO / "tests" / "helpers" / "stray_processes.py")],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.monotonic() + 120
    while not (tmp_path / "token").exists() and time.monotonic() < deadline:
        assert proc.poll() is None, "the nested run ended early"
        time.sleep(0.2)
    token = (tmp_path / "token").read_text()
    return proc, token


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGKILL])
def test_a_run_ended_from_outside_leaves_no_process_behind(tmp_path, sig):
    stranger = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(120)"],
                                env={k: v for k, v in os.environ.items() if k != VAR},
                                start_new_session=True)  # not ours: must survive
    try:
        proc, token = nested_run(tmp_path)
        started = owned(token)
        assert len(started) >= 3, started  # the node, the CLI daemon, the stubborn one
        proc.send_signal(sig)
        proc.wait(30)
        deadline = time.monotonic() + 20
        while owned(token) and time.monotonic() < deadline:
            time.sleep(0.2)
        assert not owned(token), [open(f"/proc/{p}/cmdline").read() for p in owned(token)]
        assert start_time(stranger.pid) is not None and stranger.poll() is None
    finally:
        stranger.kill()
        stranger.wait()


def test_a_run_writes_its_ros_logs_in_a_folder_of_its_own_removed_when_it_passes(tmp_path):
    """(Every node's rcl log file and every launch's folder went to the user's ~/.ros/log:
    some 300 files a run.)"""
    home = tmp_path / "home"
    home.mkdir()
    env = {k: v for k, v in os.environ.items() if k not in ("ROS_LOG_DIR", "ROS_HOME")}
    res = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider",
                          str(REPO / "tests" / "helpers" / "ros_logs.py")],
                         env={**env, "HOME": str(home), "GSO_LOGS_OUT": str(tmp_path)},
                         capture_output=True, text=True, timeout=300)
    assert res.returncode == 0, res.stdout + res.stderr
    used = (tmp_path / "ros_log_dir").read_text()
    assert not used.startswith(str(home)) and not os.path.exists(used)
    assert not (home / ".ros").exists(), list((home / ".ros").rglob("*"))
