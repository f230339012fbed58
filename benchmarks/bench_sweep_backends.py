"""Sweep throughput on both backends, same sweep, this machine: the local process pool
and Ray (a local instance started by the sweep, as `--backend ray` without --address),
and the memory of one worker (peak resident set size, sampled every 0.1 s).

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_sweep_backends.py)
Prints numbers only; nothing is asserted.
"""
import os
import tempfile
import threading
import time
from pathlib import Path

from gso_experiments.scenario import load_scenario
from gso_experiments.sweep import sweep

GAMMAS, SEEDS, MINUTES = [0.0, 0.01], 4, 20.0


def rss_mb(pid: int) -> float:
    try:
        for line in Path(f"/proc/{pid}/status").read_text().splitlines():
            if line.startswith("VmRSS:"):
                return int(line.split()[1]) / 1024
    except OSError:
        pass
    return 0.0


def worker_pids(backend: str) -> list[int]:
    """The processes that run the tasks: the pool's children, or Ray's task workers."""
    me, pids = os.getpid(), []
    for d in Path("/proc").iterdir():
        if not d.name.isdigit():
            continue
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
            ppid = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
        except (OSError, ValueError, IndexError):
            continue
        if (backend == "local" and ppid == me) or (backend == "ray" and
                                                   cmd.startswith("ray::compute")):
            pids.append(int(d.name))
    return pids


def measure(backend: str, workers: int) -> tuple[float, float, float]:
    peak, stop = [0.0], threading.Event()

    def sample():
        while not stop.is_set():
            for pid in worker_pids(backend):
                peak[0] = max(peak[0], rss_mb(pid))
            time.sleep(0.1)
    sc = load_scenario("spherical_distal").with_overrides(minutes=MINUTES)
    with tempfile.TemporaryDirectory() as d:
        watcher = threading.Thread(target=sample, daemon=True)
        watcher.start()
        t0 = time.perf_counter()
        doc = sweep(sc, GAMMAS, SEEDS, Path(d), workers=workers, show_progress=False,
                    backend=backend)
        wall = time.perf_counter() - t0
        stop.set()
        watcher.join()
    return doc["simulated_hours"], wall, peak[0]


if __name__ == "__main__":
    workers = os.cpu_count() or 1
    runs = len(GAMMAS) * SEEDS
    print(f"sweep of {runs} runs x {MINUTES:g} simulated min (spherical_distal), "
          f"{workers} workers")
    for backend in ("local", "ray"):
        hours, wall, peak = measure(backend, workers)
        print(f"  {backend:5s}: {wall:6.1f} s wall (Ray: including starting the instance), "
              f"{hours / (wall / 60):5.2f} simulated h per wall minute, "
              f"worker peak RSS {peak:5.0f} MB")
