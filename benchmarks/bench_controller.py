"""µs per Homeokinetic.step() for 2x2, 3x3, 8x8 (closed toy loop, learning on).

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_controller.py)
Prints numbers only; nothing is asserted (shared, noisy machines).
"""
import numpy as np
from timing import best_per_call

from gso_controller.homeokinesis import Homeokinetic, HomeokineticParams


def bench(n: int, steps: int = 100_000, repeats: int = 5) -> float:
    ctl = Homeokinetic(n, n, HomeokineticParams(gamma=0.01))
    rng = np.random.default_rng(0)
    xs = [np.ascontiguousarray(r) for r in 0.3 * rng.uniform(-1, 1, (1000, n))]
    for x in xs:  # warm-up (and compile, if the numba cache is cold)
        ctl.step(x)
    return best_per_call(ctl.step, xs, steps, repeats) * 1e6


if __name__ == "__main__":
    print("controller step (public Homeokinetic.step, best of 5 x 100k steps)")
    for n in (2, 3, 8):
        print(f"  {n}x{n}: {bench(n):6.2f} us/step")
