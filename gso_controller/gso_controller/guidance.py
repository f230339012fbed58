"""Guidance pieces that compose from outside the controller (no ROS import).

Each turns something observable into a teaching signal for
`Homeokinetic.set_motor_teaching` / `set_sensor_teaching` / `set_reward`.
The teacher nodes and the in-process runner both use these classes.
"""

from __future__ import annotations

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
        out = xa.copy()
        for i, c in enumerate(self.components):
            if c is not None:
                out[i] = c
        return out
