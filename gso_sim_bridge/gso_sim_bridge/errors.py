"""Errors a caller of the simulator catches without loading an engine: importing ode_lib
(numba, llvmlite) costs a MuJoCo bridge 0.5 s of CPU at its start for nothing."""


class OdeUnavailable(RuntimeError):
    """libode cannot be loaded here (not installed, or not the double-precision build)."""
