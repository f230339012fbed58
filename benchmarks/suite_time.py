"""How long `make test` takes from a plain clone, idle and with one core kept busy.

    python benchmarks/suite_time.py            # idle, then one core busy
    python benchmarks/suite_time.py --idle     # idle only
    python benchmarks/suite_time.py --busy     # one core busy only

Each run clones this checkout's HEAD into a temporary folder (no ../shared beside it, as
a user's clone), runs `make test` there in a clean environment (HOME and PATH only, so
nothing of this shell's venv leaks in) and prints the wall time of the whole command
(with `make setup`), pytest's own line (tests passed, time of the tests) and the CPU it
used. "One core busy": a pure-Python spin loop runs beside the suite for its whole length.
The shared VM's speed drifts by 10-20 % within a day (the same tests take that much more
CPU): before each run a fixed pure-Python workload is timed ("speed"), to compare runs.
Takes ~20 min for both; prints numbers, asserts nothing (see docs/benchmarks.md).
"""
from __future__ import annotations

import argparse
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def clean_env() -> dict:
    path = ":".join(p for p in os.environ.get("PATH", "").split(":")
                    if p and not p.startswith(str(REPO)) and "/.venv/" not in p)
    return {"HOME": os.environ.get("HOME", "/root"), "PATH": path, "LANG": "C.UTF-8"}


def speed_ms() -> float:
    """A fixed pure-Python workload, best of 3, in ms (on an idle core: before the run)."""
    best = float("inf")
    for _ in range(3):
        start = time.perf_counter()
        sum(i * i for i in range(2_000_000))
        best = min(best, time.perf_counter() - start)
    return best * 1000


def one_run(busy: bool) -> dict:
    folder = Path(tempfile.mkdtemp(prefix="gso-suite-"))
    spin = None
    speed = speed_ms()
    try:
        subprocess.run(["git", "clone", "-q", str(REPO), str(folder / "p")], check=True)
        if busy:
            spin = subprocess.Popen([sys.executable, "-c", "while True: pass"],
                                    start_new_session=True)
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        start = time.monotonic()
        res = subprocess.run(["make", "test"], cwd=folder / "p", env=clean_env(),
                             stdin=subprocess.DEVNULL, capture_output=True, text=True,
                             start_new_session=True)
        wall = time.monotonic() - start
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
    finally:
        if spin is not None:
            os.killpg(spin.pid, signal.SIGKILL)
            spin.wait()
        shutil.rmtree(folder, ignore_errors=True)
    log = Path(tempfile.gettempdir()) / f"suite_time-{'busy' if busy else 'idle'}.log"
    log.write_text(res.stdout + res.stderr)
    tail = [line for line in res.stdout.splitlines() if re.search(r" in [\d.]+s", line)]
    return {"busy": busy, "rc": res.returncode, "wall_s": wall, "log": log, "speed": speed,
            "cpu_s": (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime),
            "pytest": tail[-1].strip("= ") if tail else res.stdout[-300:],
            "failed": [line for line in res.stdout.splitlines()
                       if line.startswith(("FAILED", "ERROR"))]}


def main() -> int:
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    g = p.add_mutually_exclusive_group()
    g.add_argument("--idle", action="store_true", help="only the idle run")
    g.add_argument("--busy", action="store_true", help="only the run with one core busy")
    a = p.parse_args()
    modes = [False] if a.idle else [True] if a.busy else [False, True]
    head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO, text=True,
                          capture_output=True).stdout.strip()
    print(f"machine: {os.cpu_count()} cores; HEAD {head}")
    for busy in modes:
        r = one_run(busy)
        print(f"{'one core busy' if busy else 'idle':14s} exit {r['rc']}  make test "
              f"{r['wall_s'] / 60:.0f} min {r['wall_s'] % 60:.0f} s (with setup)  "
              f"CPU {r['cpu_s']:.0f} s  speed {r['speed']:.0f} ms  pytest: {r['pytest']}  "
              f"(output: {r['log']})", flush=True)
        for line in r["failed"]:
            print(f"    {line}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
