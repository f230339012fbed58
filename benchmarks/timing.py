"""The one best-of timing loop of the benchmarks."""
import time
from collections.abc import Callable, Sequence


def best_per_call(step: Callable, inputs: Sequence, calls: int, repeats: int) -> float:
    """Best over `repeats` of the mean wall seconds of step(inputs[k % len]) over `calls`."""
    best = float("inf")
    n = len(inputs)
    for _ in range(repeats):
        t0 = time.perf_counter()
        for k in range(calls):
            step(inputs[k % n])
        best = min(best, (time.perf_counter() - t0) / calls)
    return best
