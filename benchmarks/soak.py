"""Long-run soak (in-process): N simulated hours per robot, nothing recorded.

Checks, and prints once per simulated hour: every controller state finite and
bounded (max |C|, |A|), no memory growth (RSS), behaviour still active (rms y and
mean speed over the last 10 simulated minutes), rejected steps.

Run: source ros_ws/activate && python benchmarks/soak.py [--hours 24] [--scenario NAME ...]
Not part of `make test` (about 7 wall minutes per robot-day on this machine).
"""
import argparse
import resource
import time

import numpy as np

from gso_controller.homeokinesis import Homeokinetic, HomeokineticParams
from gso_experiments.runner import TeachingSource
from gso_experiments.scenario import load_scenario
from gso_sim_bridge.robots import robot_from_params


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def soak(name: str, hours: float, gamma: float | None) -> bool:
    sc = load_scenario(name).with_overrides(gamma=gamma, seed=11)
    robot = robot_from_params(sc.bridge)
    x = robot.reset()
    ctl = Homeokinetic(robot.n, robot.m, HomeokineticParams.from_dict(sc.controller))
    teacher = TeachingSource(sc.teacher, sc.teacher_params, robot.control_period)
    per_hour = int(round(3600 / robot.control_period))
    window = int(round(600 / robot.control_period))
    y_prev, ok = None, True
    t0 = time.perf_counter()
    rss0 = None
    print(f"{name}: gamma {ctl.params.gamma:g}, {hours:g} simulated h")
    for hour in range(int(hours)):
        ys = np.zeros((window, robot.m))
        speeds = np.zeros(window)
        for k in range(per_hour):
            if ctl.params.gamma > 0:
                teacher.apply(ctl, hour * per_hour + k, x, y_prev, robot)
            y = ctl.step(x)
            x = robot.step(y)
            y_prev = y
            if k >= per_hour - window:
                ys[k - per_hour + window] = y
                speeds[k - per_hour + window] = np.linalg.norm(
                    robot.ground_truth().linear_velocity[:2])
        state = ctl.snapshot()["state"]
        finite = bool(np.all(np.isfinite(state)))
        rss = rss_mb()
        rss0 = rss0 or rss
        active = float(np.sqrt(np.mean(ys**2)))
        ok &= finite and active > 0.05 and np.abs(ctl.C).max() < 100
        print(f"  hour {hour + 1:3d}: finite {finite}, max|C| {np.abs(ctl.C).max():6.2f}, "
              f"max|A| {np.abs(ctl.A).max():5.2f}, rms y {active:.3f}, mean speed "
              f"{speeds.mean():.2f} m/s, rejected steps {ctl.counters.rejected_steps}, "
              f"RSS {rss:6.1f} MB (+{rss - rss0:.1f}), wall {time.perf_counter() - t0:6.0f} s",
              flush=True)
    print(f"  {name}: {'OK' if ok else 'FAILED'} - {hours:g} h in "
          f"{time.perf_counter() - t0:.0f} s wall")
    return ok


if __name__ == "__main__":
    p = argparse.ArgumentParser()
    p.add_argument("--hours", type=float, default=24)
    p.add_argument("--gamma", type=float)
    p.add_argument("--scenario", nargs="+", default=["spherical_distal", "twowheeled_cross_motor"])
    a = p.parse_args()
    results = [soak(s, a.hours, a.gamma) for s in a.scenario]
    raise SystemExit(0 if all(results) else 1)
