"""In-process runner against the physics floor, per scenario, in one process: wall time per
control step of a whole run (controller, teacher, record, summary) over the time of the
robot's physics alone (Robot.step with random motors: MuJoCo, sensors, noise). Then the
throughput of a small sweep on all cores.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_runner.py)
Targets (issue 14): runner <= 1.3x physics per control step, every scenario; a 60-min
SPHERICAL run in <= 20 s on one core. Prints numbers only; nothing is asserted.
"""
import os
import tempfile
import time
from pathlib import Path

import numpy as np

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario, scenario_names
from gso_experiments.sweep import sweep
from gso_sim_bridge.robots import robot_from_params

MINUTES = 3.0


def physics_us(scenario, steps: int) -> float:
    robot = robot_from_params(scenario.bridge)
    ys = np.random.default_rng(0).uniform(-1, 1, (997, robot.m))
    t0 = time.perf_counter()
    for k in range(steps):
        robot.step(ys[k % 997])
    return (time.perf_counter() - t0) / steps * 1e6


if __name__ == "__main__":
    print(f"runner / physics per control step, one core (best of 2 x {MINUTES:g} simulated "
          "min each, alternated)")
    for name in scenario_names():
        sc = load_scenario(name).with_overrides(minutes=MINUTES)
        steps = int(round(MINUTES * 60 / 0.01))
        run(sc.with_overrides(minutes=0.05), record=False)  # warm-up
        runner, physics = [], []
        for _ in range(2):
            runner.append(run(sc, record=False).wall_seconds / steps * 1e6)
            physics.append(physics_us(sc, steps))
        r, p = min(runner), min(physics)
        print(f"  {name:28s}: runner {r:6.1f} us  physics {p:6.1f} us  ratio {r / p:4.2f}x "
              f"(target <= 1.3x)  real-time factor {1e4 / r:5.0f}x")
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
    print(f"  => the Fig. 5 protocol (9 gamma x 20 x 60 min = 180 h) would take "
          f"{180 / per_min:.1f} wall minutes")
