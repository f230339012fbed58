"""In-process runner speed: real-time factor per robot (one core) and the throughput of
a small sweep on all cores (simulated hours per wall minute).

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_runner.py)
Targets (issue): a 60-min SPHERICAL run in <= 20 s (>= 180x) on one core; the Fig. 5
protocol (>= 6 gamma x 20 x 60 min) in < 30 min on 2 cores. Prints numbers only.
"""
import os
import tempfile
import time
from pathlib import Path

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario
from gso_experiments.sweep import sweep

if __name__ == "__main__":
    print("in-process run, one core, record off (best of 2 x 10 simulated min)")
    for name in ("spherical_distal", "twowheeled_cross_motor", "twowheeled_motor_teaching"):
        sc = load_scenario(name).with_overrides(minutes=10, gamma=0.01)
        best = min(run(sc, record=False).wall_seconds for _ in range(2))
        print(f"  {name:26s}: {600 / best:5.0f}x real time "
              f"(60 simulated min in {6 * best:.1f} s)")
    workers = os.cpu_count() or 1
    sc = load_scenario("spherical_distal").with_overrides(minutes=10)
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        doc = sweep(sc, [0.0, 0.01], workers * 2, Path(d), workers=workers, show_progress=False)
        wall = time.perf_counter() - t0
    hours = doc["simulated_hours"]
    per_min = hours / (wall / 60)
    print(f"sweep: {doc['total_runs']} runs x 10 min on {workers} workers: {hours:.2f} simulated h "
          f"in {wall:.1f} s = {per_min:.1f} simulated h per wall minute")
    print(f"  => the Fig. 5 protocol (7 gamma x 20 x 60 min = 140 h) would take "
          f"{140 / per_min:.1f} wall minutes")
