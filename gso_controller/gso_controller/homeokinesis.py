"""The homeokinetic controllers with guidance (no ROS import).

Two controllers of LpzRobots, each exactly as written out in `docs/homeokinesis.md`, each
computed by its compiled kernel: `Homeokinetic` is `Sox` (Martius & Herrmann, Box 1 and
Box 2; the paper's controller, `_kernel.py`), `InvertMotorNStep` the controller of the
2007 reward runs (Martius, Herrmann & Der 2007, `_kernel_imn.py`). One shell (`Controller`)
owns the state of either and is what the nodes and the in-process runner call.

    ctl = Homeokinetic(n_sensors=3, n_motors=3, params=HomeokineticParams(gamma=0.01))
    ctl.set_motor_teaching(y_target)   # for the next step only
    y = ctl.step(x)                    # x: (n,) sensor values, y: (m,) motors in [-1, 1]
    ctl = make_controller("invertmotornstep", 3, 3, {"gamma": 0.99, "root_error": 3})
"""

from __future__ import annotations

import dataclasses
import math
import os
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import numpy as np

from gso_msgs_py.spec import ParamSpec

from . import _kernel as K
from . import _kernel_imn as KI
from . import state_file

# --- parameters ------------------------------------------------------------------------

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("eps_c", 0.1, 0.0, 5.0, "controller learning rate epsilon_C"),
    ParamSpec("eps_a", 0.1, 0.0, 5.0, "world-model learning rate epsilon_A"),
    ParamSpec("gamma", 0.01, 0.0, 100.0, "guidance factor gamma (teaching strength)"),
    ParamSpec("sense", 1.0, 0.0, 100.0, "sensitivity factor of the controller update"),
    ParamSpec("creativity", 0.0, 0.0, 1.0, "feeds the averaged postdiction error into the input"),
    ParamSpec("harmony", 0.0, 0.0, 5.0, "harmony term of the controller update"),
    ParamSpec("causeaware", 0.01, 0.0, 1.0,
              "model update uses y + causeaware*pinv(A) xi (default: 0.01 with the extended "
              "model, 0 without)"),
    ParamSpec("damping", 1e-5, 0.0, 0.1, "pulls A, C to their native values; decays S, b"),
    ParamSpec("logarithmic", False, None, None, "minimise log|v|^2 instead of |v|^2"),
    ParamSpec("extended_model", True, None, None, "learn the sensor-to-sensor model S",
              runtime=False),
    ParamSpec("init_feedback_strength", 1.0, 0.0, 10.0, "diagonal c0 of the initial C",
              runtime=False),
)
IMN_PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("eps_c", 0.1, 0.0, 5.0, "controller learning rate epsilon_C"),
    ParamSpec("eps_a", 0.1, 0.0, 5.0, "world-model learning rate epsilon_A"),
    ParamSpec("gamma", 0.01, 0.0, 100.0, "guidance factor gamma: teaching strength (LpzRobots' "
              "'teacher') and the reward's weight (its 0.99)"),
    ParamSpec("root_error", 0, 0, 3, "minimise |e| instead of |e|^2: 1 the controller's error, "
              "2 the model's, 3 both (LpzRobots' rootE; the 2007 runs: 3)"),
    ParamSpec("log_error", 0, 0, 3, "minimise log|e|^2: 1 controller, 2 model, 3 both "
              "(LpzRobots' logaE)"),
    ParamSpec("factor_b", 0.2, 0.0, 10.0, "learning rate of the model bias, times eps_a"),
    ParamSpec("squash_size", 0.01, 1e-6, 1.0, "updates of C, A, SD, b are clipped to this "
              "(of h: 10 times it)"),
    ParamSpec("use_sd", True, None, None, "the model also sees the sensors' first and second "
              "derivatives (LpzRobots' useSD; the 2007 runs: on)", runtime=False),
    ParamSpec("init_feedback_strength", 1.0, 0.0, 10.0, "diagonal c0 of the initial C",
              runtime=False),
)


class _ParamsBehaviour:
    """Methods of the parameter dataclasses, whose fields come from a spec table."""

    SPECS: ClassVar[tuple[ParamSpec, ...]] = ()
    DERIVED: ClassVar[dict] = {}  # name -> default derived from the other fields

    def __post_init__(self):
        for name, derive in self.DERIVED.items():
            if getattr(self, name) is None:
                object.__setattr__(self, name, derive(self))
        by_name = {s.name: s for s in self.SPECS}
        for f in dataclasses.fields(self):
            spec = by_name[f.name]
            value = getattr(self, f.name)
            spec.check(value)
            d = spec.default
            object.__setattr__(self, f.name, bool(value) if isinstance(d, bool) else
                               int(value) if isinstance(d, int) else float(value))

    @classmethod
    def from_dict(cls, cfg: dict):
        """From a parameter dict (e.g. the node's ROS parameters); other keys are ignored,
        missing ones take the defaults."""
        return cls(**{f.name: cfg[f.name] for f in dataclasses.fields(cls) if f.name in cfg})

    def runtime_values(self) -> dict:
        """The parameters that may change while running, by name."""
        return {s.name: getattr(self, s.name) for s in self.SPECS if s.runtime}

    def as_vector(self, names) -> np.ndarray:
        """The kernel's parameter vector (its PARAM_NAMES, in order), float64."""
        return np.array([float(getattr(self, name)) for name in names], dtype=np.float64)


def _params_class(name: str, specs: tuple[ParamSpec, ...], derived: dict, doc: str):
    cls = dataclasses.make_dataclass(
        name, [(s.name, type(s.default) | None if s.name in derived else type(s.default),
                dataclasses.field(default=None if s.name in derived else s.default))
               for s in specs],
        bases=(_ParamsBehaviour,), frozen=True)
    cls.SPECS, cls.DERIVED = specs, derived
    cls.__module__, cls.__doc__ = __name__, doc
    return cls


HomeokineticParams = _params_class(
    "HomeokineticParams", PARAM_SPECS,
    {"causeaware": lambda p: 0.01 if p.extended_model else 0.0},
    "Sox's parameters, one field per PARAM_SPECS entry (its default); validated on "
    "creation. causeaware None: 0.01 with the extended model, else 0.")
InvertMotorNStepParams = _params_class(
    "InvertMotorNStepParams", IMN_PARAM_SPECS, {},
    "InvertMotorNStep's parameters, one field per IMN_PARAM_SPECS entry.")
SPEC_BY_NAME = {spec.name: spec for spec in PARAM_SPECS}
assert set(K.PARAM_NAMES) <= set(SPEC_BY_NAME), "kernel reads a parameter without a spec"
assert set(KI.PARAM_NAMES) <= {s.name for s in IMN_PARAM_SPECS}


def validate_param(name: str, value, specs: tuple[ParamSpec, ...] = PARAM_SPECS):
    """Return the checked value or raise ValueError with a readable reason."""
    spec = next((s for s in specs if s.name == name), None)
    if spec is None:
        raise ValueError(f"unknown parameter {name!r}")
    spec.check(value)
    return bool(value) if isinstance(spec.default, bool) else float(value)


_F64 = np.dtype(np.float64)  # (`is` against it: the fast path of _shaped, at every step)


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


# --- the shell -------------------------------------------------------------------------


class Controller:
    """A compiled controller: y = tanh(C x + h), learning from the world model A, b (and
    S or SD). The kernel (kind) decides how it learns; this class owns its state."""

    kind: ClassVar[str] = ""
    kernel: ClassVar = None  # module: state_layout, workspace_size, entry_points, PARAM_NAMES
    params_class: ClassVar[type] = None
    matrices: ClassVar[tuple[str, ...]] = ()  # the state's named blocks, as attributes

    def __init__(self, n_sensors: int, n_motors: int, params=None):
        if int(n_sensors) < 1 or int(n_motors) < 1:
            raise ValueError(f"need n_sensors, n_motors >= 1, got {n_sensors}, {n_motors}")
        self.n, self.m = int(n_sensors), int(n_motors)
        self._n_shape = (self.n,)
        self._params = params if params is not None else self.params_class()
        self._p = self._params.as_vector(self.kernel.PARAM_NAMES)
        self._layout = self.kernel.state_layout(self.n, self.m)
        self._s = np.zeros(self._layout["size"][0])
        self._g = np.zeros(K.G_TARGET + max(self.n, self.m))
        self._y = np.zeros(self.m)
        self._info = np.zeros(K.N_INFO + self.m)
        self._ws = np.zeros(self.kernel.workspace_size(self.n, self.m))  # the step's scratch
        self._trace, self._trace_row = np.empty(0), 0  # see record_into
        self._reward = math.nan  # the next step's reward (NaN: none), see set_reward
        # the kernel without type dispatch: every array passed is float64 C-contiguous
        # (owned here, or checked by _shaped)
        self._k_step, self._k_motor, self._k_sensor = self.kernel.entry_points()
        self.counters = Counters()
        self.reset()

    # ------------------------------------------------------------------ state
    def reset(self) -> None:
        """Back to the initial state (params kept)."""
        self._initial_state()
        self._g[:] = 0.0
        self._reward = math.nan
        self._info[:] = 0.0
        self.counters = Counters()

    def _initial_state(self) -> None:
        raise NotImplementedError

    def _view(self, name: str) -> np.ndarray:
        off, shape = self._layout[name]
        return self._s[off:off + int(np.prod(shape))].reshape(shape)

    def __getattr__(self, name: str):
        # the state's named blocks (C, h, A, b, and S or SD) as views
        if name in type(self).matrices:
            return self._view(name)
        raise AttributeError(f"{type(self).__name__} has no attribute {name!r}")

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
    def params(self):
        return self._params

    def update_params(self, **changes):
        """Change parameters at run time (effective at the next step). Raises ValueError
        (nothing changed) for an unknown, invalid or start-up-only parameter."""
        specs = {s.name: s for s in self.params_class.SPECS}
        for name in changes:
            spec = specs.get(name)
            if spec is None:
                raise ValueError(f"unknown parameter {name!r}")
            if not spec.runtime and changes[name] != getattr(self._params, name):
                raise ValueError(f"{name} cannot be changed at run time")
        new = dataclasses.replace(self._params, **changes)
        self._params, self._p = new, new.as_vector(self.kernel.PARAM_NAMES)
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
        """Act (and remember x, y) without changing the learned matrices."""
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
        return {"kind": self.kind, "n": self.n, "m": self.m, "state": self._s.copy(),
                "params": dataclasses.asdict(self._params),
                "counters": dataclasses.asdict(self.counters)}

    def restore(self, snap: dict, params=None) -> None:
        """Restore a snapshot; raises ValueError (nothing changed) if it does not fit.
        params: use these instead of the snapshot's (which must still be valid)."""
        if snap.get("kind", "homeokinetic") != self.kind:
            raise ValueError(f"snapshot is of a {snap.get('kind')} controller, this is "
                             f"{self.kind}")
        if (int(snap["n"]), int(snap["m"])) != (self.n, self.m):
            raise ValueError(f"snapshot is for {snap['n']}x{snap['m']} sensors x motors, "
                             f"controller is {self.n}x{self.m}")
        state = np.asarray(snap["state"], dtype=np.float64)
        if state.shape != self._s.shape or not np.all(np.isfinite(state)):
            raise ValueError("snapshot state has the wrong size or non-finite values")
        saved = params_from_saved(snap["params"], type(self))
        counters = snap.get("counters") or {}
        if set(counters) - {f.name for f in dataclasses.fields(Counters)}:
            raise ValueError(f"snapshot counters {sorted(counters)} are not the controller's")
        params = saved if params is None else params
        self._s[:] = state
        self._params, self._p = params, params.as_vector(self.kernel.PARAM_NAMES)
        self.counters = Counters(**counters)
        self._g[:] = 0.0
        self._reward = math.nan

    def save(self, path: str | os.PathLike) -> Path:
        """Atomic save (see state_file.write); returns the file written."""
        snap = self.snapshot()
        return state_file.write(path, self.n, self.m, snap["params"], snap["counters"],
                                snap["state"], kind=self.kind)

    def load(self, path: str | os.PathLike) -> None:
        """Load a file written by `save`. Raises state_file.NotOurs / Damaged (both
        ValueError) or FileNotFoundError; the state is unchanged then."""
        saved = state_file.read(path)
        self.restore(_snapshot_of(saved))

    @classmethod
    def from_file(cls, path: str | os.PathLike) -> Controller:
        saved = state_file.read(path)
        klass = CONTROLLERS[saved.kind] if cls is Controller else cls
        ctl = klass(saved.n, saved.m, params_from_saved(saved.params, klass))
        ctl.restore(_snapshot_of(saved))
        return ctl


def _snapshot_of(saved: state_file.Saved) -> dict:
    return {"kind": saved.kind, "n": saved.n, "m": saved.m, "state": saved.state,
            "params": saved.params, "counters": saved.counters}


class Homeokinetic(Controller):
    """Sox: homeokinetic controller y = tanh(C x + h) with world model x' = A y + S x + b."""

    kind = "homeokinetic"
    kernel = K
    params_class = HomeokineticParams
    matrices = ("C", "h", "A", "b", "S", "v_avg")

    def _initial_state(self) -> None:
        n, m = self.n, self.m
        self._s[:] = 0.0
        self.C[:] = self._params.init_feedback_strength * np.eye(m, n)
        self.A[:] = np.eye(n, m)
        self.S[:] = 0.05 * np.eye(n)


class InvertMotorNStep(Controller):
    """InvertMotorNStep (Martius, Herrmann & Der 2007): y = tanh(C x + h) with the world
    model x' = A y + b + SD (x', x'') (docs/homeokinesis.md)."""

    kind = "invertmotornstep"
    kernel = KI
    params_class = InvertMotorNStepParams
    matrices = ("C", "h", "A", "b", "SD")

    def _initial_state(self) -> None:
        KI.initial_state(self._s, self.n, self.m, self._params.init_feedback_strength)


CONTROLLERS: dict[str, type[Controller]] = {"homeokinetic": Homeokinetic,
                                            "invertmotornstep": InvertMotorNStep}


def make_controller(kind: str, n_sensors: int, n_motors: int,
                    cfg: dict | None = None) -> Controller:
    """A controller by kind from a parameter dict (other keys ignored, missing ones the
    defaults); ValueError with the reason for an unknown kind or a bad value."""
    if kind not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {kind!r}")
    cls = CONTROLLERS[kind]
    return cls(n_sensors, n_motors, cls.params_class.from_dict(cfg or {}))


def params_from_saved(params: dict, cls: type[Controller] = Homeokinetic):
    """The parameters of a state file; state_file.Damaged if they are not the
    controller's (unknown keys, wrong types or ranges)."""
    pcls = cls.params_class
    names = {f.name for f in dataclasses.fields(pcls)}
    if not isinstance(params, dict) or set(params) - names:
        raise state_file.Damaged(f"state file params {sorted(params)} are not the "
                                 f"controller's {sorted(names)}")
    try:
        return pcls(**params)
    except (TypeError, ValueError) as exc:
        raise state_file.Damaged(f"state file params: {exc}") from None


def warm_up() -> None:
    """Compile (first time) or load (numba cache) every kernel path of both controllers:
    steps with and without learning, motor and sensor teaching, reward, a rejected step."""
    for cls in CONTROLLERS.values():
        ctl = cls(2, 2, cls.params_class(gamma=0.1))
        x = np.array([0.1, -0.1])
        for k in range(60):
            ctl.set_sensor_teaching(x) if k % 2 else ctl.set_motor_teaching(x)
            ctl.set_reward(0.5)
            ctl.step(x)
        ctl.step_no_learning(x)
        ctl.step(np.array([1e200, -1e200]))


__all__ = ["Controller", "Homeokinetic", "HomeokineticParams", "InvertMotorNStep",
           "InvertMotorNStepParams", "CONTROLLERS", "make_controller", "PARAM_SPECS",
           "IMN_PARAM_SPECS", "ParamSpec", "validate_param", "Errors", "Counters", "warm_up"]
