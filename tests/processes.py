"""What a test run owns, and its end: every process the run starts (nodes, launchers, CLI
daemons, Ray, sweeps) inherits the run's token in its environment (GSO_TEST_RUN), and only
processes carrying it are ever signalled. A reaper (this file run as a program) outlives
pytest by a few seconds: however the run ends - normally, Ctrl-C, SIGTERM from a time limit,
SIGKILL - what it started is ended, INT -> TERM -> KILL.

    python tests/processes.py PID TOKEN    (started by conftest.py: the reaper of one run)
"""
from __future__ import annotations

import os
import signal
import sys
import time
from pathlib import Path

VAR = "GSO_TEST_RUN"


def _stat(pid: int) -> list[str] | None:
    """The fields of /proc/PID/stat after the command name (state, ppid, ...), None if the
    process is gone."""
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    except OSError:
        return None


def start_time(pid: int) -> int | None:
    """The kernel's start time of a process (to tell a reused pid), None if it is gone."""
    fields = _stat(pid)
    return None if fields is None else int(fields[19])


def parent(pid: int) -> int | None:
    """The parent's pid, None if the process is gone."""
    fields = _stat(pid)
    return None if fields is None else int(fields[1])


def children(pid: int) -> list[int]:
    """The pids whose parent is `pid`."""
    return [int(d.name) for d in Path("/proc").iterdir()
            if d.name.isdigit() and parent(int(d.name)) == pid]


def descendants(pid: int) -> list[int]:
    """Children, their children, ... of `pid`."""
    found, todo = [], [pid]
    while todo:
        kids = children(todo.pop())
        found.extend(kids)
        todo.extend(kids)
    return found


def alive(pid: int) -> bool:
    """Running (not gone, not a zombie)."""
    fields = _stat(pid)
    return fields is not None and fields[0] != "Z"


def owned(token: str, exclude: tuple[int, ...] = ()) -> list[int]:
    """The processes whose environment carries this run's token (or a nested run's: its
    token begins with ours), not zombies, except `exclude`."""
    mark = f"{VAR}={token}".encode()
    found = []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit() or int(d.name) in exclude:
            continue
        try:
            env = (d / "environ").read_bytes()
        except OSError:
            continue
        fields = _stat(int(d.name))
        if fields is not None and fields[0] != "Z" and \
                any(v.startswith(mark) for v in env.split(b"\0")):
            found.append(int(d.name))
    return found


def end(pids: list[int], grace: float = 3.0) -> list[int]:
    """INT, then TERM, then KILL, each after `grace` s for the ones still alive; returns the
    ones that had to be killed."""
    started = {p: start_time(p) for p in pids}

    def alive() -> list[int]:
        return [p for p in pids if started[p] is not None and start_time(p) == started[p]]
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGKILL):
        left = alive()
        if not left:
            return []
        for p in left:
            try:
                os.kill(p, sig)
            except OSError:
                pass
        if sig == signal.SIGKILL:
            return left
        deadline = time.monotonic() + grace
        while alive() and time.monotonic() < deadline:
            time.sleep(0.05)
    return alive()


def end_owned(token: str, grace: float = 3.0) -> list[int]:
    """End every process of the run but the caller; returns the pids found."""
    pids = owned(token, exclude=(os.getpid(),))
    end(pids, grace)
    return pids


def reap(pid: int, token: str) -> None:
    """Wait for the test run's pytest (pid) to end, then end what it left behind."""
    born = start_time(pid)
    while born is not None and start_time(pid) == born:
        time.sleep(0.5)
    end_owned(token)


if __name__ == "__main__":
    for sig in (signal.SIGINT, signal.SIGHUP, signal.SIGTERM):
        signal.signal(sig, signal.SIG_IGN)  # only the run's end ends the reaper
    reap(int(sys.argv[1]), sys.argv[2])
