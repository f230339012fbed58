"""Physics-only cost per control step (10 ms) of each robot on each engine, and the
real-time factor it allows: Robot.step with random motors, one core.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_physics.py)
Prints numbers only.
"""
import numpy as np
from timing import best_per_call

from gso_sim_bridge import ode_lib
from gso_sim_bridge.registry import make_robot


def cost(kind: str, physics: str, arena: str, periods: int = 5_000,
         repeats: int = 3) -> tuple[float, float, int]:
    robot = make_robot(kind, physics=physics, arena=arena)
    ys = [np.ascontiguousarray(r) for r in np.random.default_rng(0).uniform(-1, 1, (997, robot.m))]
    best = best_per_call(robot.step, ys, periods, repeats)
    return robot.control_period / best, best * 1e6, robot.substeps


if __name__ == "__main__":
    engines = ["mujoco"] + (["ode"] if ode_lib.available() else [])
    print(f"physics only (Robot.step with random motors, best of 3 x 5k control periods); "
          f"engines: {', '.join(engines)}")
    for kind, arena in [("spherical", "none"), ("spherical", "walls"),
                        ("twowheeled", "walls"), ("twowheeled", "cluttered")]:
        for physics in engines:
            factor, us, substeps = cost(kind, physics, arena)
            print(f"  {kind:10s} {arena:9s} {physics:6s}: {us:7.1f} us/period ({substeps:2d} "
                  f"physics steps)  real-time factor {factor:6.0f}x")
