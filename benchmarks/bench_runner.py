"""In-process runner against the physics floor, per scenario, in one process: wall time per
control step of a whole run (controller, teacher, record, summary) over the time of the
robot's physics alone (Robot.step with random motors: MuJoCo, sensors, noise). Then the
throughput of a small sweep on all cores.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_runner.py [NAME ...]:
only the scenarios named, without the sweep)
Targets (issue 31): runner <= 1.15x physics per control step on MuJoCo, <= 1.4x on ODE; a 60-min
SPHERICAL run in <= 20 s on one core. Prints numbers only; nothing is asserted.
"""
import os
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario, scenario_names
from gso_experiments.sweep import sweep
from gso_sim_bridge import ode_lib
from gso_sim_bridge.registry import robot_from_params

MINUTES = 2.0
REPEATS = 7


def physics_us(scenario, motors: np.ndarray) -> float:
    """Robot.step alone, driven by the motor commands the controller gave in the run:
    the same physics, step for step, as the run computed."""
    robot = robot_from_params(scenario.bridge)
    t0 = time.perf_counter()
    for y in motors:
        robot.step(y)
    return (time.perf_counter() - t0) / len(motors) * 1e6


if __name__ == "__main__":
    print(f"runner / physics per control step, one core (the best of {REPEATS} x "
          f"{MINUTES:g} simulated min each, alternated; physics: Robot.step replaying the "
          "run's own motor commands; guidance from the start)")
    chosen = sys.argv[1:]
    engines = ("mujoco", "ode") if ode_lib.available() else ("mujoco",)
    targets = {"mujoco": 1.15, "ode": 1.4}  # (issue 31: the floor is physics + kernel)
    for name in chosen or scenario_names():
        for physics_name in engines:
            sc = load_scenario(name)
            if sc.robot == "mjcf" and physics_name != "mujoco":
                continue  # (a model file of one's own runs on MuJoCo only)
            sc = sc.with_overrides(minutes=MINUTES, physics=physics_name)
            sc.controller["guidance_start"] = 0.0  # guided from the first step: the stricter
            motors = run(sc, dtype=np.float64).trajectory.y  # (also the warm-up)
            steps = len(motors)  # control steps (a 2007 reward run steps every 20 ms)
            period_us = MINUTES * 60 / steps * 1e6
            runner, physics = [], []
            for _ in range(REPEATS):
                runner.append(run(sc, record=False).wall_seconds / steps * 1e6)
                physics.append(physics_us(sc, motors))
            r, p = min(runner), min(physics)
            print(f"  {name:26s} {physics_name:6s}: runner {r:6.1f} us  physics {p:6.1f} us  "
                  f"ratio {r / p:4.2f}x (target <= {targets[physics_name]}x)  real-time "
                  f"factor {period_us / r:5.0f}x")
    if chosen:
        sys.exit(0)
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
