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

from gso_experiments.runner import Episode
from gso_experiments.scenario import load_scenario

WINDOW_S = 600.0  # the last 10 simulated minutes of each hour


def rss_mb() -> float:
    with open("/proc/self/statm") as f:
        return int(f.read().split()[1]) * resource.getpagesize() / 2**20


def soak(name: str, hours: float, gamma: float | None) -> bool:
    sc = load_scenario(name).with_overrides(gamma=gamma, seed=11)
    episode = Episode(sc)  # the runner's own step protocol, run on for hours
    robot, ctl = episode.robot, episode.ctl
    per_hour = int(round(3600 / robot.control_period))
    window = int(round(WINDOW_S / robot.control_period))
    ok, rss0, t0 = True, None, time.perf_counter()
    print(f"{name}: gamma {ctl.params.gamma:g}, {hours:g} simulated h")
    for hour in range(int(hours)):
        episode.advance(per_hour - window)
        trace = np.empty((window, robot.n + 2 * robot.m))
        body = np.empty((window, 18))
        ctl.record_into(trace)
        episode.advance(window, body.reshape(-1))
        ctl.record_into(None)
        ys = trace[:, robot.n:robot.n + robot.m]
        speeds = np.linalg.norm(body[:, 3:5], axis=1)  # world-frame vx, vy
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
