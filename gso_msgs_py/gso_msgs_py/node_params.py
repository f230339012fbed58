"""Declaring ROS parameters from one table, with descriptors and readable
refusals. Used by every node of the stack, so all of them validate alike:

- rclpy itself refuses a wrong type, a read-only change and a value outside
  `floating_point_range` / `integer_range`;
- the callback installed here refuses NaN/inf, values outside `choices`, and
  whatever the node's own `check(name, value)` refuses (it raises ValueError
  with the reason), answering SetParametersResult(successful=False, reason=...).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)


@dataclass(frozen=True)
class Param:
    name: str
    default: object
    description: str
    low: float | None = None
    high: float | None = None
    read_only: bool = False
    choices: tuple[str, ...] | None = None

    def descriptor(self) -> ParameterDescriptor:
        d = ParameterDescriptor(name=self.name, description=self.description,
                                read_only=self.read_only)
        if self.choices:
            d.additional_constraints = "one of: " + ", ".join(self.choices)
        if self.low is not None or self.high is not None:
            low = self.low if self.low is not None else -1e300
            high = self.high if self.high is not None else 1e300
            if isinstance(self.default, bool):
                pass
            elif isinstance(self.default, int):
                d.integer_range = [IntegerRange(from_value=int(max(low, -2**62)),
                                                to_value=int(min(high, 2**62)), step=0)]
            elif isinstance(self.default, float):
                d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                             to_value=float(high), step=0.0)]
        return d


def check_value(spec: Param, value) -> None:
    """Raise ValueError with a reason if `value` is not acceptable for `spec`."""
    if isinstance(value, float) and not math.isfinite(value):
        raise ValueError(f"{spec.name} must be finite, got {value}")
    if spec.choices is not None and value not in spec.choices:
        raise ValueError(f"{spec.name} must be one of {', '.join(spec.choices)}, got {value!r}")
    if isinstance(value, (int, float)) and not isinstance(value, bool):
        if spec.low is not None and value < spec.low:
            raise ValueError(f"{spec.name} must be >= {spec.low}, got {value}")
        if spec.high is not None and value > spec.high:
            raise ValueError(f"{spec.name} must be <= {spec.high}, got {value}")


def declare(node, specs: Sequence[Param],
            check: Callable[[str, object], None] | None = None,
            on_change: Callable[[dict], None] | None = None) -> dict:
    """Declare all `specs` on `node` and install validation; returns the
    start values by name. Values from a params file or the command line are
    checked too: an invalid start value raises ValueError."""
    by_name = {s.name: s for s in specs}
    values = {}
    for spec in specs:
        param = node.declare_parameter(spec.name, spec.default, spec.descriptor())
        values[spec.name] = param.value
        check_value(spec, param.value)
        if check is not None:
            check(spec.name, param.value)

    def callback(params) -> SetParametersResult:
        changes = {}
        for p in params:
            spec = by_name.get(p.name)
            if spec is None:
                continue  # e.g. use_sim_time: rclpy's own
            try:
                check_value(spec, p.value)
                if check is not None:
                    check(p.name, p.value)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
            changes[p.name] = p.value
        if changes and on_change is not None:
            try:
                on_change(changes)
            except ValueError as exc:
                return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(callback)
    return values
