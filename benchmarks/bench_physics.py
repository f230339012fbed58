"""Physics-only real-time factor per robot: control periods per second x 10 ms.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_physics.py)
Targets (issue): >= 300x SPHERICAL, >= 150x TwoWheeled in the cluttered arena, one core.
Prints numbers only.
"""
import numpy as np
from timing import best_per_call

from gso_sim_bridge.robots import make_robot


def rtf(kind: str, arena: str, periods: int = 20_000, repeats: int = 3) -> tuple[float, float]:
    robot = make_robot(kind, arena=arena)
    ys = [np.ascontiguousarray(r) for r in np.random.default_rng(0).uniform(-1, 1, (997, robot.m))]
    best = best_per_call(robot.step, ys, periods, repeats)
    return robot.control_period / best, best * 1e6


if __name__ == "__main__":
    print("physics only (Robot.step with random motors, best of 3 x 20k control periods)")
    for kind, arena in [("spherical", "none"), ("spherical", "walls"),
                        ("twowheeled", "walls"), ("twowheeled", "cluttered")]:
        factor, us = rtf(kind, arena)
        print(f"  {kind:10s} {arena:9s}: {us:6.1f} us/period  real-time factor {factor:6.0f}x")
