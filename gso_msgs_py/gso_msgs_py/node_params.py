"""Declaring ROS parameters from one table, with descriptors and readable
refusals. Used by every node of the stack, so all of them validate alike.

rclpy's split is followed: a change is *validated* in the on-set callback
(refused with SetParametersResult(successful=False, reason=...)) and
*applied* in the post-set callback, after rclpy has stored it.

- rclpy itself refuses a wrong type, a read-only change and a value outside
  `floating_point_range` / `integer_range`;
- an integer given for a double (`-p gamma:=1`, `ros2 param set ... gamma 1`) is
  taken as that double, at start and at run time;
- the callback installed here refuses what the spec refuses (`ParamSpec.check`: type,
  NaN/inf, range, choices) and whatever the node's own `validate(new_cfg, changes)`
  refuses (ValueError);
- an invalid start value raises StartupError: one line, exit code 2 (node_main).
"""

from __future__ import annotations

from collections.abc import Callable, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import ParameterException
from rclpy.parameter import Parameter

from .spec import Param, ParamSpec


class StartupError(ValueError):
    """The node cannot start with this configuration (reported in one line, exit 2)."""


class NothingToRun(Exception):
    """The configuration asks the node for nothing (a teacher of kind none): it says so
    in one line and ends with exit 0."""


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The rclpy descriptor of a spec: description, read-only, range, choices."""
    d = ParameterDescriptor(name=spec.name, description=spec.description,
                            read_only=spec.read_only)
    if spec.choices:
        d.additional_constraints = "one of: " + ", ".join(spec.choices)
    if spec.low is None and spec.high is None or isinstance(spec.default, bool):
        return d
    low = spec.low if spec.low is not None else -1e300
    high = spec.high if spec.high is not None else 1e300
    if isinstance(spec.default, int):
        d.integer_range = [IntegerRange(from_value=int(max(low, -2**62)),
                                        to_value=int(min(high, 2**62)), step=0)]
    elif isinstance(spec.default, float):
        d.floating_point_range = [FloatingPointRange(from_value=float(low),
                                                     to_value=float(high), step=0.0)]
    return d


def _as_double(param: Parameter) -> Parameter:
    """An integer parameter as the double it stands for (other types unchanged)."""
    if param.type_ == Parameter.Type.INTEGER:
        return Parameter(param.name, Parameter.Type.DOUBLE, float(param.value))
    if param.type_ == Parameter.Type.INTEGER_ARRAY:
        return Parameter(param.name, Parameter.Type.DOUBLE_ARRAY, [float(v) for v in param.value])
    return param


def declare(node, specs: Sequence[ParamSpec],
            validate: Callable[[dict, dict], None] | None = None,
            apply: Callable[[dict], None] | None = None) -> dict:
    """Declare all `specs` on `node` and install validation; returns the start
    values by name. validate(new_cfg, changes) raises ValueError to refuse a
    change (it is also called once with the whole start configuration);
    apply(changes) runs after rclpy has stored an accepted change."""
    by_name = {s.name: s for s in specs}
    doubles = {s.name for s in specs if s.is_double}
    # integers for doubles at start (-p gamma:=1): rclpy would refuse the type
    overrides = getattr(node, "_parameter_overrides", {})
    for name in doubles & set(overrides):
        overrides[name] = _as_double(overrides[name])
    values = {}
    for spec in specs:
        try:
            param = node.declare_parameter(spec.name, spec.default, descriptor(spec))
        except ParameterException as exc:
            raise StartupError(f"parameter {spec.name}: {_first_line(exc)}") from None
        try:
            spec.check(param.value)
        except ValueError as exc:
            raise StartupError(f"parameter {exc}") from None
        values[spec.name] = param.value
    if validate is not None:
        try:
            validate(dict(values), dict(values))
        except ValueError as exc:
            raise StartupError(str(exc)) from None

    def pre_set(params: list[Parameter]) -> list[Parameter]:
        return [_as_double(p) if p.name in doubles else p for p in params]

    def on_set(params) -> SetParametersResult:
        changes = {p.name: p.value for p in params if p.name in by_name}
        try:
            for name, value in changes.items():
                by_name[name].check(value)
            if changes and validate is not None:
                validate({**values, **changes}, changes)
        except ValueError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
        return SetParametersResult(successful=True)

    def post_set(params) -> None:
        changes = {p.name: p.value for p in params if p.name in by_name}
        values.update(changes)
        if changes and apply is not None:
            apply(changes)

    node.add_pre_set_parameters_callback(pre_set)
    node.add_on_set_parameters_callback(on_set)
    node.add_post_set_parameters_callback(post_set)
    return values


ROS_OWN = ("use_sim_time", "start_type_description_service")  # declared by rclpy itself


def params_files(args: list[str] | None = None) -> list[str]:
    """The --params-file paths among the ROS arguments of args (default sys.argv)."""
    import sys
    args = list(sys.argv if args is None else args)
    ros = args[args.index("--ros-args") + 1:] if "--ros-args" in args else []
    return [path for flag, path in zip(ros, ros[1:], strict=False) if flag == "--params-file"]


def wildcard_only(node_name: str, args: list[str] | None = None) -> set[str]:
    """Names the params files give in wildcard sections (`/**:`, `/*:`) and not in a
    section of this node: they address every node, and a node without such a parameter
    ignores it, as ROS nodes do (a misspelled name in the node's own section is still
    refused)."""
    import yaml
    wild, own = set(), set()
    for path in params_files(args):
        try:
            with open(path, encoding="utf-8") as f:
                doc = yaml.safe_load(f)
        except (OSError, ValueError, yaml.YAMLError):
            continue  # (reported by node_main.check_params_files)
        for key, body in (doc.items() if isinstance(doc, dict) else ()):
            names = (body or {}).get("ros__parameters") if isinstance(body, dict) else None
            if not isinstance(names, dict):
                continue
            node = str(key).removeprefix("/**/").lstrip("/")
            if "*" in node:
                wild |= set(names)
            elif node == node_name:
                own |= set(names)
    return wild - own


def unknown_overrides(node, known: set[str] | None = None) -> list[str]:
    """The parameters given to the node (-p, --params-file) that it does not declare
    (known: more names to accept), ROS's own, qos_overrides.* and wildcard-section
    names (wildcard_only) left out."""
    known = (set(node._parameters) | set(known or ()) | set(ROS_OWN)
             | wildcard_only(node.get_name()))
    return sorted(n for n in getattr(node, "_parameter_overrides", {})
                  if n not in known and not n.startswith("qos_overrides."))


def refuse_unknown(node, names: list[str], known) -> None:
    """StartupError naming the unknown parameters, with the closest known name of each
    (a misspelled key must not silently run with the default)."""
    if not names:
        return
    import difflib
    hints = []
    for name in names:
        close = difflib.get_close_matches(name, sorted(known), n=1, cutoff=0.7)
        hints.append(f"'{name}'" + (f" (did you mean '{close[0]}'?)" if close else ""))
    raise StartupError(f"{node.get_name()}: unknown parameter{'s' if len(names) > 1 else ''} "
                       f"{', '.join(hints)}")


def check_overrides(node) -> None:
    """Refuse to start with a parameter the node does not have (one line, exit 2)."""
    refuse_unknown(node, unknown_overrides(node), node._parameters)


def _first_line(exc: Exception) -> str:
    text = " ".join(str(exc).split())
    return text if len(text) < 300 else text[:297] + "..."


__all__ = ["Param", "ParamSpec", "StartupError", "NothingToRun", "declare", "descriptor",
           "check_overrides", "unknown_overrides", "refuse_unknown", "params_files",
           "wildcard_only"]
