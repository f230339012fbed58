"""The homeokinetic controller with guidance (no ROS import).

Implements `docs/homeokinesis.md` (Martius & Herrmann, Box 1 and Box 2; the
LpzRobots `Sox` update) through the compiled kernel in `_kernel.py`.

    ctl = Homeokinetic(n_sensors=3, n_motors=3, params=HomeokineticParams(gamma=0.01))
    ctl.set_motor_teaching(y_target)   # for the next step only
    y = ctl.step(x)                    # x: (n,) sensor values, y: (m,) motors in [-1, 1]
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from gso_msgs_py.spec import ParamSpec

from . import _kernel as K
from . import state_file

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("eps_c", 0.1, 0.0, 5.0, "controller learning rate epsilon_C"),
    ParamSpec("eps_a", 0.1, 0.0, 5.0, "world-model learning rate epsilon_A"),
    ParamSpec("gamma", 0.01, 0.0, 100.0, "guidance factor gamma (teaching strength)"),
    ParamSpec("sense", 1.0, 0.0, 100.0, "sensitivity factor of the controller update"),
    ParamSpec("creativity", 0.0, 0.0, 1.0, "feeds the averaged postdiction error into the input"),
    ParamSpec("harmony", 0.0, 0.0, 5.0, "harmony term of the controller update"),
    ParamSpec("causeaware", 0.01, 0.0, 1.0,
              "model update uses y + causeaware*pinv(A) xi (default 0 without extended model)"),
    ParamSpec("damping", 1e-5, 0.0, 0.1, "pulls A, C to their native values; decays S, b"),
    ParamSpec("logarithmic", False, None, None, "minimise log|v|^2 instead of |v|^2"),
    ParamSpec("extended_model", True, None, None, "learn the sensor-to-sensor model S",
              runtime=False),
    ParamSpec("init_feedback_strength", 1.0, 0.0, 10.0, "diagonal c0 of the initial C",
              runtime=False),
)
SPEC_BY_NAME = {spec.name: spec for spec in PARAM_SPECS}


def validate_param(name: str, value) -> float | bool:
    """Return the checked value or raise ValueError with a readable reason."""
    spec = SPEC_BY_NAME.get(name)
    if spec is None:
        raise ValueError(f"unknown parameter {name!r}")
    spec.check(value)
    return bool(value) if isinstance(spec.default, bool) else float(value)


class _ParamsBehaviour:
    """Methods of HomeokineticParams, whose fields come from PARAM_SPECS."""

    def __post_init__(self):
        for name, derive in DERIVED_DEFAULTS.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, derive(self))
        for f in dataclasses.fields(self):
            object.__setattr__(self, f.name, validate_param(f.name, getattr(self, f.name)))

    @classmethod
    def from_dict(cls, cfg: dict) -> HomeokineticParams:
        """From a parameter dict (e.g. the node's ROS parameters); other keys are
        ignored, missing ones take the defaults; causeaware -1 means the default."""
        kw = {f.name: cfg[f.name] for f in dataclasses.fields(cls) if f.name in cfg}
        if kw.get("causeaware") == -1.0:
            kw["causeaware"] = None
        return cls(**kw)

    def runtime_values(self) -> dict:
        """The parameters that may change while running, by name."""
        return {s.name: getattr(self, s.name) for s in PARAM_SPECS if s.runtime}

    def as_vector(self) -> np.ndarray:
        """The kernel's parameter vector (layout: _kernel.PARAM_NAMES), float64."""
        return np.array([float(getattr(self, name)) for name in K.PARAM_NAMES],
                        dtype=np.float64)


_F64 = np.dtype(np.float64)  # (`is` against it: the fast path of _shaped, at every step)

# a default that depends on other parameters: None in the dataclass, derived on creation
DERIVED_DEFAULTS = {"causeaware": lambda p: 0.01 if p.extended_model else 0.0}
assert set(K.PARAM_NAMES) <= set(SPEC_BY_NAME), "kernel reads a parameter without a spec"

HomeokineticParams = dataclasses.make_dataclass(
    "HomeokineticParams",
    [(s.name, type(s.default) | None if s.name in DERIVED_DEFAULTS else type(s.default),
      dataclasses.field(default=None if s.name in DERIVED_DEFAULTS else s.default))
     for s in PARAM_SPECS],
    bases=(_ParamsBehaviour,), frozen=True)
HomeokineticParams.__module__ = __name__
HomeokineticParams.__doc__ = (
    "Controller parameters, one field per PARAM_SPECS entry (its default); validated on "
    "creation. causeaware None: 0.01 with the extended model, else 0.")


@dataclass
class Errors:
    """Errors of the last learning step (squared norms)."""

    prediction: float = 0.0  # |xi|^2
    postdiction: float = 0.0  # |v|^2
    teaching: float | None = None  # |y_G - y|^2 when teaching was applied
    learned: bool = False


@dataclass
class Counters:
    steps: int = 0
    rejected_steps: int = 0  # updates refused because they would be non-finite
    rejected_inputs: int = 0  # ValueError raised for bad x or targets


class Homeokinetic:
    """Homeokinetic controller y = tanh(C x + h) with world model x' = A y + S x + b."""

    def __init__(self, n_sensors: int, n_motors: int,
                 params: HomeokineticParams | None = None):
        if int(n_sensors) < 1 or int(n_motors) < 1:
            raise ValueError(f"need n_sensors, n_motors >= 1, got {n_sensors}, {n_motors}")
        self.n, self.m = int(n_sensors), int(n_motors)
        self._n_shape = (self.n,)
        self._params = params if params is not None else HomeokineticParams()
        self._p = self._params.as_vector()
        self._layout = K.state_layout(self.n, self.m)
        self._s = np.zeros(self._layout["size"][0])
        self._g = np.zeros(K.G_TARGET + max(self.n, self.m))
        self._y = np.zeros(self.m)
        self._info = np.zeros(K.N_INFO + self.m)
        self._ws = np.zeros(K.workspace_size(self.n, self.m))  # the step's scratch
        self._trace, self._trace_row = np.empty(0), 0  # see record_into
        self._reward = math.nan  # the next step's reward (NaN: none), see set_reward
        # the kernel without type dispatch: every array passed is float64 C-contiguous
        # (owned here, or checked by _shaped)
        self._k_step, self._k_motor, self._k_sensor = K.entry_points()
        self.counters = Counters()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial state of the spec (params kept)."""
        n, m = self.n, self.m
        self._s[:] = 0.0
        self.C[:] = self._params.init_feedback_strength * np.eye(m, n)
        self.A[:] = np.eye(n, m)
        self.S[:] = 0.05 * np.eye(n)
        self._g[:] = 0.0
        self._reward = math.nan
        self._info[:] = 0.0
        self.counters = Counters()

    def _view(self, name: str) -> np.ndarray:
        off, shape = self._layout[name]
        return self._s[off:off + int(np.prod(shape))].reshape(shape)

    C = property(lambda self: self._view("C"), doc="(m, n) controller matrix")
    h = property(lambda self: self._view("h"), doc="(m,) controller bias")
    A = property(lambda self: self._view("A"), doc="(n, m) model matrix")
    b = property(lambda self: self._view("b"), doc="(n,) model bias")
    S = property(lambda self: self._view("S"), doc="(n, n) sensor-to-sensor model")
    v_avg = property(lambda self: self._view("v_avg"), doc="(n,) averaged postdiction error")

    @property
    def t(self) -> int:
        """Number of steps taken so far."""
        return int(self._s[0])

    @property
    def errors(self) -> Errors:
        i = self._info
        return Errors(prediction=float(i[K.I_PREDICTION]), postdiction=float(i[K.I_POSTDICTION]),
                      teaching=float(i[K.I_TEACHING]) if i[K.I_TEACHING_APPLIED] else None,
                      learned=bool(i[K.I_LEARNED]))

    # ------------------------------------------------------------- parameters
    @property
    def params(self) -> HomeokineticParams:
        return self._params

    def update_params(self, **changes) -> HomeokineticParams:
        """Change parameters at run time (effective at the next step).
        Raises ValueError (nothing changed) for an unknown, invalid or
        start-up-only parameter."""
        for name in changes:
            spec = SPEC_BY_NAME.get(name)
            if spec is None:
                raise ValueError(f"unknown parameter {name!r}")
            if not spec.runtime and changes[name] != getattr(self._params, name):
                raise ValueError(f"{name} cannot be changed at run time")
        new = dataclasses.replace(self._params, **changes)
        self._params, self._p = new, new.as_vector()
        return new

    # --------------------------------------------------------------- guidance
    def _shaped(self, vec, size: int, what: str) -> np.ndarray:
        """Contiguous float64 vector of shape (size,) or ValueError (counted)."""
        if type(vec) is np.ndarray and vec.dtype is _F64 and vec.shape == (size,) \
                and vec.flags.c_contiguous:
            return vec  # the common case, without a conversion
        try:
            a = np.ascontiguousarray(vec, dtype=np.float64)
        except (TypeError, ValueError):
            self.counters.rejected_inputs += 1
            raise ValueError(f"{what} must be {size} numbers, got {vec!r}") from None
        if a.shape != (size,):
            self.counters.rejected_inputs += 1
            raise ValueError(f"{what} must have shape ({size},), got {a.shape}")
        return a

    def _not_finite(self, what: str, a: np.ndarray) -> ValueError:
        self.counters.rejected_inputs += 1
        return ValueError(f"{what} must be finite, got {a.tolist()}")

    def set_motor_teaching(self, y_target) -> None:
        """Motor target y_G (m,) for the next step; clipped to [-0.95, 0.95]."""
        y_g = self._shaped(y_target, self.m, "motor teaching target")
        if not self._k_motor(self._g, y_g):  # checks and clips in compiled code
            raise self._not_finite("motor teaching target", y_g)

    def set_sensor_teaching(self, x_target) -> None:
        """Sensor target x_G (n,) for the next step (distal teaching). The step turns it
        into the motor target clip(A+ (x_G - b), 0.95) with the world model A, b as they
        are now (before that step learns); `last_motor_target` tells the result."""
        x_g = self._shaped(x_target, self.n, "sensor teaching target")
        if not self._k_sensor(self._g, x_g):
            raise self._not_finite("sensor teaching target", x_g)

    def set_reward(self, reward: float) -> None:
        """Scalar reward for the next step: scales the controller update by
        clip(1 - gamma tanh(r), 0.01, 2)."""
        r = float(reward)
        if not math.isfinite(r):
            self.counters.rejected_inputs += 1
            raise ValueError(f"reward must be finite, got {r}")
        self._reward = r

    @property
    def teaching_pending(self) -> bool:
        """True if a motor or sensor target is set for the next step."""
        return self._g[K.G_KIND] != K.TEACH_NONE

    @property
    def last_motor_target(self) -> np.ndarray | None:
        """The motor target y_G the last step was given (after its clip; a sensor target
        converted), None if it was given none (copy)."""
        if self._info[K.I_TARGET_GIVEN]:
            return self._info[K.I_TARGET:K.I_TARGET + self.m].copy()
        return None

    def record_into(self, buf: np.ndarray | None) -> None:
        """From the next step on, each step writes x, y and the motor target it was given
        (NaN: none) into the next row of buf: float64, C-contiguous, shape (T, n + 2 m);
        after T steps nothing more is written. None: stop. (The in-process runner's record,
        written by the compiled step: no per-step copies in Python.)"""
        if buf is None:
            self._trace, self._trace_row = np.empty(0), 0
            return
        width = self.n + 2 * self.m
        if not (type(buf) is np.ndarray and buf.dtype is _F64 and buf.ndim == 2
                and buf.shape[1] == width and buf.flags.c_contiguous and buf.flags.writeable):
            raise ValueError(f"record buffer must be a writeable C-contiguous float64 array "
                             f"of shape (T, {width})")
        self._trace, self._trace_row = buf.reshape(-1), 0

    # ------------------------------------------------------------------- step
    def step(self, x) -> np.ndarray:
        """Learn from the last transition and act. x: (n,) sensors. Returns (m,)."""
        return self._step(x, True)

    def step_no_learning(self, x) -> np.ndarray:
        """Act (and remember x, y) without changing C, h, A, b, S."""
        return self._step(x, False)

    def _step(self, x, learn: bool) -> np.ndarray:
        # finiteness is checked in the kernel; the common case (a float64 vector of the
        # right size) without a call of _shaped
        xa = x if type(x) is np.ndarray and x.dtype is _F64 and x.shape == self._n_shape \
            and x.flags.c_contiguous else self._shaped(x, self.n, "sensor vector")
        status = self._k_step(self._s, self._p, xa, self._g, self._y, self._info, self._ws,
                              self._trace, self._trace_row, self._reward, learn)
        if status == K.BAD_INPUT:  # (the teaching stays for the next step)
            self.counters.rejected_inputs += 1
            raise ValueError(f"sensor vector must be finite, got {xa.tolist()}")
        self._trace_row += 1
        self._reward = math.nan  # guidance is for one step only, used or not
        if status == K.REJECTED:
            self.counters.rejected_steps += 1
        else:
            self.counters.steps += 1
        return self._y.copy()

    # --------------------------------------------------------------- snapshot
    def snapshot(self) -> dict:
        """Everything needed to continue exactly (a copy)."""
        return {"n": self.n, "m": self.m, "state": self._s.copy(),
                "params": dataclasses.asdict(self._params),
                "counters": dataclasses.asdict(self.counters)}

    def restore(self, snap: dict, params: HomeokineticParams | None = None) -> None:
        """Restore a snapshot; raises ValueError (nothing changed) if it does not fit.
        params: use these instead of the snapshot's (which must still be valid)."""
        if (int(snap["n"]), int(snap["m"])) != (self.n, self.m):
            raise ValueError(f"snapshot is for {snap['n']}x{snap['m']} sensors x motors, "
                             f"controller is {self.n}x{self.m}")
        state = np.asarray(snap["state"], dtype=np.float64)
        if state.shape != self._s.shape or not np.all(np.isfinite(state)):
            raise ValueError("snapshot state has the wrong size or non-finite values")
        saved = params_from_saved(snap["params"])
        counters = snap.get("counters") or {}
        if set(counters) - {f.name for f in dataclasses.fields(Counters)}:
            raise ValueError(f"snapshot counters {sorted(counters)} are not the controller's")
        params = saved if params is None else params
        self._s[:] = state
        self._params, self._p = params, params.as_vector()
        self.counters = Counters(**counters)
        self._g[:] = 0.0
        self._reward = math.nan

    def save(self, path: str | os.PathLike) -> Path:
        """Atomic save (see state_file.write); returns the file written."""
        snap = self.snapshot()
        return state_file.write(path, self.n, self.m, snap["params"], snap["counters"],
                                snap["state"])

    def load(self, path: str | os.PathLike) -> None:
        """Load a file written by `save`. Raises state_file.NotOurs / Damaged (both
        ValueError) or FileNotFoundError; the state is unchanged then."""
        saved = state_file.read(path)
        self.restore({"n": saved.n, "m": saved.m, "state": saved.state,
                      "params": saved.params, "counters": saved.counters})

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> Homeokinetic:
        saved = state_file.read(path)
        ctl = cls(saved.n, saved.m, params_from_saved(saved.params))
        ctl.restore({"n": saved.n, "m": saved.m, "state": saved.state,
                     "params": saved.params, "counters": saved.counters})
        return ctl


def params_from_saved(params: dict) -> HomeokineticParams:
    """HomeokineticParams from a state file's params; state_file.Damaged if they
    are not ours (unknown keys, wrong types or ranges)."""
    names = {f.name for f in dataclasses.fields(HomeokineticParams)}
    if not isinstance(params, dict) or set(params) - names:
        raise state_file.Damaged(f"state file params {sorted(params)} are not the "
                                 f"controller's {sorted(names)}")
    try:
        return HomeokineticParams(**params)
    except (TypeError, ValueError) as exc:
        raise state_file.Damaged(f"state file params: {exc}") from None


def warm_up() -> None:
    """Compile (first time) or load (numba cache) every kernel path: steps with
    and without learning, motor and sensor teaching, reward, a rejected step."""
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=0.1))
    x = np.array([0.1, -0.1])
    for k in range(12):
        ctl.set_sensor_teaching(x) if k % 2 else ctl.set_motor_teaching(x)
        ctl.set_reward(0.5)
        ctl.step(x)
    ctl.step_no_learning(x)
    ctl.step(np.array([1e200, -1e200]))


__all__ = ["Homeokinetic", "HomeokineticParams", "PARAM_SPECS", "ParamSpec",
           "validate_param", "Errors", "Counters", "warm_up"]
