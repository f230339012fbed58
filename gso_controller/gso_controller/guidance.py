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
        y = np.asarray(y_prev, dtype=np.float64)
        if y.shape != (len(self.permutation),):
            raise ValueError(f"previous motor outputs must have shape "
                             f"({len(self.permutation)},), got {y.shape}")
        if not np.all(np.isfinite(y)):
            raise ValueError("previous motor outputs must be finite")
        src = y[list(self.permutation)]
        taught = np.asarray(self.signs) * src
        if self.threshold > 0:
            taught = np.where(np.abs(src) < self.threshold, y, taught)
        return taught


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
        xa = np.asarray(x, dtype=np.float64)
        if xa.shape != (len(self.components),):
            raise ValueError(f"sensor vector must have shape ({len(self.components)},), "
                             f"got {xa.shape}")
        fixed, values = self._fixed
        out = xa.copy()
        out[fixed] = values  # (one assignment for all fixed components: run at every step)
        return out

    @functools.cached_property
    def _fixed(self) -> tuple[np.ndarray, np.ndarray]:
        """Indices of the fixed components and their values."""
        idx = [i for i, c in enumerate(self.components) if c is not None]
        return np.array(idx, dtype=np.intp), np.array([float(self.components[i]) for i in idx])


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


REWARDS = ("speed", "spin")


@dataclass(frozen=True)
class RewardFunction:
    """The rewards of Martius, Herrmann & Der 2007 (LpzRobots'
    simulations/reinforcement), from the body's motion, times `scale`:

    speed: r = tanh(|v| / speed_reference - 1), |v| the 3-D speed in m/s: -0.76 at
        rest, 0 (neutral) at speed_reference (4 m/s in 2007), towards 1 above;
    spin:  r = |w_z| / spin_reference - 1, w_z the turning rate about the world
        vertical in rad/s: -1 without turning, 0 (neutral) at spin_reference (3 rad/s).
    The controller scales its update by rho = clip(1 - gamma tanh(r), 0.01, 2): a
    positive r slows change (the behaviour persists), a negative one speeds it up."""

    kind: str = "speed"
    speed_reference: float = 4.0  # m/s
    spin_reference: float = 3.0  # rad/s
    scale: float = 1.0

    def __post_init__(self):
        if self.kind not in REWARDS:
            raise ValueError(f"reward kind must be one of {REWARDS}, got {self.kind!r}")
        for name in ("speed_reference", "spin_reference"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be > 0, got {value}")
        if not math.isfinite(self.scale):
            raise ValueError(f"reward scale must be finite, got {self.scale}")

    def reward(self, linear_velocity_world: np.ndarray,
               angular_velocity_world: np.ndarray) -> float:
        return self._reward_of(linear_velocity_world if self.kind == "speed"
                               else angular_velocity_world)

    def _reward_of(self, world_vector) -> float:
        """r from the one world-frame vector this kind rewards (velocity or turning)."""
        if self.kind == "speed":
            v = np.asarray(world_vector, dtype=np.float64)
            r = math.tanh(math.sqrt(v.dot(v)) / self.speed_reference - 1.0)  # |v| = sqrt(v.v)
        else:
            r = abs(float(world_vector[2])) / self.spin_reference - 1.0
        return self.scale * r

    def reward_from_odometry(self, quaternion_wxyz, linear_body, angular_body) -> float:
        """The same reward from odometry as published (pose quaternion, body-frame
        twist): used by the reward teacher node and the in-process runner alike. Only
        the vector the reward needs is rotated into the world frame."""
        used, other = ((linear_body, angular_body) if self.kind == "speed"
                       else (angular_body, linear_body))
        world = quaternion_matrix(*quaternion_wxyz) @ np.asarray(used, dtype=np.float64)
        w = world.tolist()  # (plain floats: cheaper checks at every step)
        if not (math.isfinite(w[0] + w[1] + w[2]) and math.isfinite(sum(other))):
            raise ValueError("odometry with non-finite values")
        return self._reward_of(world)


def quaternion_matrix(w: float, x: float, y: float, z: float) -> np.ndarray:
    """Rotation matrix (body -> world) of a unit quaternion."""
    return np.array([  # (built flat: half the cost of nested lists, the same numbers)
        1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y),
        2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x),
        2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)]).reshape(3, 3)
