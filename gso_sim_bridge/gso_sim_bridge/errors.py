"""Errors a caller of the simulator catches without loading an engine: importing ode_lib
(numba, llvmlite) costs a MuJoCo bridge 0.5 s of CPU at its start for nothing."""


class OdeUnavailable(RuntimeError):
    """libode cannot be loaded here (not installed, or not the double-precision build)."""


class PhysicsDiverged(RuntimeError):
    """The simulated world has left what the body can reach (a position beyond
    robots.DIVERGED_POSITION, a speed beyond DIVERGED_SPEED or DIVERGED_SPIN, a value that
    is not finite, MuJoCo's own "simulation unstable" reset): its state is not physics any
    more. The robot keeps that state until reset()."""
