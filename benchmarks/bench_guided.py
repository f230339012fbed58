"""The guided controller step (set the teaching, then step), each kind of teaching, 3 x 3,
side by side in one process: the compiled core against the plain NumPy transcription
of the spec (tests/spec_numpy.py), and against the unguided step.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_guided.py)
Targets (issue 14): guided >= 20x faster than NumPy; guided within 1.5x of unguided.
Prints numbers only; nothing is asserted (shared, noisy machines).
"""
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))  # the NumPy spec
from spec_numpy import SpecController  # noqa: E402
from timing import best_per_call  # noqa: E402

from gso_controller.homeokinesis import Homeokinetic, HomeokineticParams

N = 3


def guided(ctl, kind: str):
    """One guided step as the runner and the node do it: teaching, then step."""
    if kind == "unguided":
        return ctl.step
    setter = {"motor": ctl.set_motor_teaching, "sensor": ctl.set_sensor_teaching,
              "reward": lambda v: ctl.set_reward(float(v[0]))}[kind]

    def call(x):
        setter(x)
        return ctl.step(x)
    return call


def us_per_step(make, kind: str, calls: int, repeats: int) -> float:
    rng = np.random.default_rng(0)
    xs = [np.ascontiguousarray(r) for r in 0.3 * rng.uniform(-1, 1, (1000, N))]
    ctl = make()
    step = guided(ctl, kind)
    for x in xs:  # warm-up (and learning on from step 10)
        step(x)
    return best_per_call(step, xs, calls, repeats) * 1e6


if __name__ == "__main__":
    params = HomeokineticParams(gamma=0.01)
    print(f"guided step {N}x{N} (teaching + step, learning on; best of 5 x 100k kernel, "
          "5 x 5k NumPy)")
    kernel = {k: us_per_step(lambda: Homeokinetic(N, N, params), k, 100_000, 5)
              for k in ("unguided", "motor", "sensor", "reward")}
    for kind in ("unguided", "motor", "sensor", "reward"):
        numpy_us = us_per_step(lambda: SpecController(N, N, params), kind, 5_000, 5)
        line = (f"  {kind:8s}: kernel {kernel[kind]:6.2f} us  numpy {numpy_us:7.1f} us  "
                f"numpy/kernel {numpy_us / kernel[kind]:5.1f}x (target >= 20x)")
        if kind != "unguided":
            line += (f"  guided/unguided {kernel[kind] / kernel['unguided']:4.2f}x "
                     "(target <= 1.5x)")
        print(line)
