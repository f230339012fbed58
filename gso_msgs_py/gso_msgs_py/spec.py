"""Parameter specs, ROS-free: one class for every tunable of the stack, and the few names
of the interface contract the ROS-free schemas need (contract.py re-exports them)."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

MODES = ("realtime", "lockstep")  # the two clock modes of the stack
JOINT_FIELDS = ("position", "velocity", "effort")  # the fields of a sensor_msgs/JointState
NS_PER_S = 1_000_000_000  # stamps are integer nanoseconds


@dataclass(frozen=True)
class ParamSpec:
    """One tunable: the single source of its default, range and meaning. The cores'
    tables (controller, teachers) and the nodes' tables are made of these; the ROS
    nodes build their ParameterDescriptors from them (node_params.descriptor)."""

    name: str
    default: object
    low: float | None
    high: float | None
    description: str
    runtime: bool = True  # may change while running
    choices: tuple[str, ...] | None = None

    def check(self, value) -> None:
        """ValueError with a reason if `value` does not fit this parameter (its type is
        the default's; an integer stands for a float)."""
        d = self.default
        if isinstance(d, bool):
            ok = isinstance(value, (bool, np.bool_))
        elif isinstance(d, int):
            ok = isinstance(value, (int, np.integer)) and not isinstance(value, bool)
        elif isinstance(d, float):
            ok = isinstance(value, (int, float, np.number)) and not isinstance(value, bool)
        elif isinstance(d, str):
            ok = isinstance(value, str)
        else:
            ok = isinstance(value, (list, tuple))
        if not ok:
            raise ValueError(f"{self.name} must be of the type of {d!r}, got "
                             f"{type(value).__name__} {value!r}")
        if isinstance(d, float) and not math.isfinite(float(value)):
            raise ValueError(f"{self.name} must be finite, got {value}")
        if isinstance(d, (int, float)) and not isinstance(d, bool):
            if self.low is not None and value < self.low:
                raise ValueError(f"{self.name} must be >= {self.low}, got {value}")
            if self.high is not None and value > self.high:
                raise ValueError(f"{self.name} must be <= {self.high}, got {value}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{self.name} must be one of {', '.join(self.choices)}, "
                             f"got {value!r}")

    @property
    def read_only(self) -> bool:
        return not self.runtime

    @property
    def is_double(self) -> bool:
        """A float, or a list of floats (an integer given for it is taken as a double)."""
        d = self.default
        return (isinstance(d, float) or isinstance(d, list) and bool(d)
                and all(isinstance(v, float) for v in d))


def Param(name: str, default, description: str, low: float | None = None,  # noqa: N802
          high: float | None = None, read_only: bool = False,
          choices: tuple[str, ...] | None = None) -> ParamSpec:
    """A node parameter, in the order node tables read best (description third)."""
    return ParamSpec(name, default, low, high, description, runtime=not read_only,
                     choices=choices)

