"""Guidance pieces that compose from outside the controller (no ROS import).

Each turns something observable into a teaching signal for
`Homeokinetic.set_motor_teaching` / `set_sensor_teaching` / `set_reward`.
The teachers (`teachers.py`) are built from these pieces; the teacher nodes and
the in-process runner both use the teachers.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from gso_msgs_py.spec import NS_PER_S


@dataclass(frozen=True)
class CrossMotorTeaching:
    """Cross-motor teaching: y_G,i(t) = s_i * y_{pi(i)}(t-1).

    permutation: 0-based source motor of each motor (paper, TwoWheeled: (1, 0)).
    signs: s_i, +1 for symmetry, -1 for anti-symmetry.
    threshold: a motor whose source value is below it in magnitude is taught
        its own previous value instead.
    """

    permutation: tuple[int, ...]
    signs: tuple[float, ...] | None = None
    threshold: float = 0.0

    def __post_init__(self):
        m = len(self.permutation)
        perm = tuple(int(i) for i in self.permutation)
        if m == 0 or any(i < 0 or i >= m for i in perm):
            raise ValueError(f"permutation must hold indices 0..{m - 1}, got {list(perm)}")
        signs = tuple(float(s) for s in (self.signs if self.signs is not None else (1.0,) * m))
        if len(signs) != m or not all(math.isfinite(s) for s in signs):
            raise ValueError(f"signs must be {m} finite numbers, got {list(signs)}")
        if not (math.isfinite(self.threshold) and self.threshold >= 0):
            raise ValueError(f"threshold must be >= 0, got {self.threshold}")
        object.__setattr__(self, "permutation", perm)
        object.__setattr__(self, "signs", signs)

    @classmethod
    def swap_pairs(cls, n_motors: int) -> CrossMotorTeaching:
        """Neighbouring motors teach each other: (1, 0, 3, 2, ...)."""
        if n_motors % 2:
            raise ValueError(f"swap_pairs needs an even number of motors, got {n_motors}")
        return cls(tuple(i ^ 1 for i in range(n_motors)))

    def target(self, y_prev: Sequence[float] | np.ndarray) -> np.ndarray:
        """Motor target from the controller's previous outputs y(t-1), shape (m,)."""
        y = y_prev if type(y_prev) is np.ndarray and y_prev.dtype == np.float64 else \
            np.asarray(y_prev, dtype=np.float64)
        perm, signs = self._arrays
        if y.shape != perm.shape:
            raise ValueError(f"previous motor outputs must have shape "
                             f"({len(self.permutation)},), got {y.shape}")
        # a sum is finite if every element is (cheap); only then is the full check needed
        if not math.isfinite(sum(y.tolist())) and not np.all(np.isfinite(y)):
            raise ValueError("previous motor outputs must be finite")
        src = y[perm]
        taught = signs * src
        if self.threshold > 0:
            taught = np.where(np.abs(src) < self.threshold, y, taught)
        return taught

    @functools.cached_property
    def _arrays(self) -> tuple[np.ndarray, np.ndarray]:
        """The permutation and the signs as arrays (built once: target runs at every step)."""
        return np.array(self.permutation, dtype=np.intp), np.array(self.signs)


@dataclass(frozen=True)
class SensorTargetRule:
    """Sensor (distal) target from the current sensors, one rule per component:
    a number fixes that component, None keeps the current value.
    The paper's SPHERICAL case x_G = (0, x_2, x_3) is `SensorTargetRule((0.0, None, None))`."""

    components: tuple[float | None, ...]

    def __post_init__(self):
        for c in self.components:
            if c is not None and not math.isfinite(float(c)):
                raise ValueError(f"sensor target components must be finite or None, got {c}")

    @classmethod
    def parse(cls, spec: Sequence[str | float]) -> SensorTargetRule:
        """From strings like ["0.0", "keep", "keep"] (the ROS parameter form)."""
        out: list[float | None] = []
        for item in spec:
            if isinstance(item, str) and item.strip().lower() in ("keep", "current", "x", ""):
                out.append(None)
            else:
                try:
                    out.append(float(item))
                except ValueError:
                    raise ValueError(f"sensor target rule entries must be a number or "
                                     f"'keep', got {item!r}") from None
        return cls(tuple(out))

    def target(self, x: Sequence[float] | np.ndarray) -> np.ndarray:
        xa = x if type(x) is np.ndarray and x.dtype == np.float64 else \
            np.asarray(x, dtype=np.float64)
        if xa.shape != (len(self.components),):
            raise ValueError(f"sensor vector must have shape ({len(self.components)},), "
                             f"got {xa.shape}")
        out = xa.copy()
        for i, value in self._fixed:  # (scalar assignments: cheaper than fancy indexing
            out[i] = value            # for the few fixed components; run at every step)
        return out

    @functools.cached_property
    def _fixed(self) -> tuple[tuple[int, float], ...]:
        """(index, value) of every fixed component."""
        return tuple((i, float(c)) for i, c in enumerate(self.components) if c is not None)


PATTERNS = ("constant", "sine", "square", "schedule")


@dataclass(frozen=True)
class MotorPattern:
    """Motor teaching target as a function of time (paper Fig. 4).

    constant: amplitude; sine / square: amplitude * sin / sign(sin) of
    2 pi (t / period) + phase_i; schedule: sine until `switch_time`, square after.
    phases: per-motor phase in radians (missing motors: 0)."""

    pattern: str = "sine"
    amplitude: float = 0.8
    period: float = 4.0  # s
    phases: tuple[float, ...] = ()
    switch_time: float = 300.0  # s, for "schedule"

    def __post_init__(self):
        if self.pattern not in PATTERNS:
            raise ValueError(f"pattern must be one of {PATTERNS}, got {self.pattern!r}")
        if not (math.isfinite(self.amplitude) and 0 <= self.amplitude <= 1):
            raise ValueError(f"amplitude must be in [0, 1], got {self.amplitude}")
        if not (math.isfinite(self.period) and self.period > 0):
            raise ValueError(f"period must be > 0, got {self.period}")
        if not all(math.isfinite(p) for p in self.phases):
            raise ValueError("phases must be finite")

    def target(self, t: float, n_motors: int) -> np.ndarray:
        """y_G (n_motors,) at time t (s)."""
        phase = np.zeros(n_motors)
        k = min(n_motors, len(self.phases))
        phase[:k] = self.phases[:k]
        if self.pattern == "constant":
            return np.full(n_motors, self.amplitude)
        s = np.sin(2 * np.pi * t / self.period + phase)
        square = self.pattern == "square" or (self.pattern == "schedule" and t >= self.switch_time)
        return self.amplitude * (np.where(s >= 0, 1.0, -1.0) if square else s)


REWARDS = ("speed", "spin", "axis")


@dataclass(frozen=True)
class RewardFunction:
    """The rewards of Martius, Herrmann & Der 2007 (LpzRobots'
    simulations/reinforcement), from the body's motion, times `scale`:

    speed: r = tanh(|v| / speed_reference - 1), |v| the 3-D speed in m/s: -0.76 at
        rest, 0 (neutral) at speed_reference (4 m/s in 2007), towards 1 above;
    spin:  r = |w_z| / spin_reference - 1, w_z the turning rate about the world
        vertical in rad/s: -1 without turning, 0 (neutral) at spin_reference (3 rad/s);
    axis:  r = +1 while body axis `axis` is the one the ball rotates about most (the
        largest |w_i| of the body-frame angular velocity), -1 otherwise: a reward for
        holding a behaviour (rolling about that axis), not for a speed.
    The controller scales its update by rho = clip(1 - gamma tanh(r), 0.01, 2): a
    positive r slows change (the behaviour persists), a negative one speeds it up."""

    kind: str = "speed"
    speed_reference: float = 4.0  # m/s
    spin_reference: float = 3.0  # rad/s
    scale: float = 1.0
    axis: int = 1  # axis: the body axis (1-3) whose rolling is rewarded

    def __post_init__(self):
        if self.kind not in REWARDS:
            raise ValueError(f"reward kind must be one of {REWARDS}, got {self.kind!r}")
        for name in ("speed_reference", "spin_reference"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value}")
        if not math.isfinite(self.scale):
            raise ValueError(f"reward scale must be finite, got {self.scale}")
        if self.axis not in (1, 2, 3):
            raise ValueError(f"reward axis must be 1, 2 or 3, got {self.axis!r}")

    def reward(self, linear_velocity_world: np.ndarray,
               angular_velocity_world: np.ndarray) -> float:
        """r from world-frame velocities (m/s, rad/s)."""
        if self.kind == "speed":
            v = np.asarray(linear_velocity_world, dtype=np.float64)
            return self._from_measure(math.sqrt(v.dot(v)))
        return self._from_measure(float(angular_velocity_world[2]))

    def _from_measure(self, value: float) -> float:
        """r from the one number this kind rewards: the speed, the turning rate about
        the world vertical, or the index (0-2) of the body axis rotated about most."""
        return self._formula(value, math.tanh, abs)

    def rewards(self, values: np.ndarray) -> np.ndarray:
        """The same r for many samples of the measure at once (a run's record)."""
        return self._formula(np.asarray(values, dtype=np.float64), np.tanh, np.abs)

    def _formula(self, value, tanh, absolute):
        if self.kind == "speed":
            r = tanh(value / self.speed_reference - 1.0)
        elif self.kind == "spin":
            r = absolute(value) / self.spin_reference - 1.0
        else:  # axis: +1 while the rewarded axis is the major axis of rotation, else -1
            r = 2.0 * (value == self.axis - 1) - 1.0
        return self.scale * r

    def measure_of_run(self, linear_velocity, angular_velocity_world,
                       angular_velocity_body) -> np.ndarray:
        """The measure this kind rewards, per sample of a run (velocities (T, 3))."""
        if self.kind == "speed":
            return np.linalg.norm(np.asarray(linear_velocity, dtype=np.float64), axis=1)
        if self.kind == "spin":
            return np.asarray(angular_velocity_world, dtype=np.float64)[:, 2]
        return np.argmax(np.abs(np.asarray(angular_velocity_body)), axis=1).astype(np.float64)

    def factor(self, r: np.ndarray, gamma: float) -> np.ndarray:
        """rho = clip(1 - gamma tanh r, 0.01, 2): what the controller's C and h updates are
        scaled by at each step (the kernels' LpzRobots setReinforcement)."""
        return np.clip(1.0 - gamma * np.tanh(r), 0.01, 2.0)

    def reward_from_odometry(self, quaternion_wxyz, linear_body, angular_body) -> float:
        """The same reward from odometry as published (pose quaternion w, x, y, z; twist
        in the body frame): used by the reward teacher node and the in-process runner
        alike. The speed is the norm of the body-frame velocity (a rotation keeps it); the
        world vertical turning rate is the rotation matrix's third row times the
        body-frame angular velocity. Plain float arithmetic: this runs at every step.
        Raises ValueError for a non-finite or wrongly sized odometry."""
        try:
            qw, qx, qy, qz = quaternion_wxyz
            vx, vy, vz = linear_body
            wx, wy, wz = angular_body
            if self.kind == "speed":
                value = math.hypot(vx, vy, vz)  # (no overflow of the squares)
            elif self.kind == "axis":
                a = (abs(wx), abs(wy), abs(wz))
                value = float(a.index(max(a)))
            else:
                value = (2.0 * (qx * qz - qw * qy) * wx + 2.0 * (qy * qz + qw * qx) * wy
                         + (1.0 - 2.0 * (qx * qx + qy * qy)) * wz)
            total = value + qw + qx + qy + qz + vx + vy + vz + wx + wy + wz
        except (TypeError, ValueError):
            raise ValueError("odometry must be a quaternion (4 numbers) and a twist (3 + 3 "
                             "numbers)") from None
        # a sum is finite if every term is (cheap); only then is the full check needed
        if not math.isfinite(total) and not all(math.isfinite(v) for v in (
                value, qw, qx, qy, qz, vx, vy, vz, wx, wy, wz)):
            raise ValueError("odometry with non-finite values")
        return self._from_measure(value)


# When guidance applies: the one rule of the controller node (each step answers a reading
# of a stamp) and of the in-process runner (step k answers the reading stamped k periods).
def start_ns(guidance_start: float) -> int:
    """guidance_start (s of simulated time) as the first stamp (ns) guidance applies to."""
    return round(float(guidance_start) * NS_PER_S)


def applies(gamma: float, guidance_start: float, stamp: int) -> bool:
    """Guidance applies at the step answering the reading stamped `stamp` (ns): gamma > 0
    and stamp >= guidance_start."""
    return gamma > 0 and stamp >= start_ns(guidance_start)


def first_step(gamma: float, guidance_start: float, period_ns: int) -> int | None:
    """The first step k, reading stamped k * period_ns, at which `applies` holds (None:
    never, gamma is 0)."""
    if not gamma > 0:
        return None
    return max(0, -(-start_ns(guidance_start) // int(period_ns)))
