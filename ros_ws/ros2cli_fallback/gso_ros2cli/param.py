"""ros2 param list|get|set|delete|describe|dump|load"""

from __future__ import annotations

import re
import sys

import yaml
from rcl_interfaces.msg import Parameter, ParameterType
from rcl_interfaces.srv import DescribeParameters, GetParameters, ListParameters, SetParameters
from rclpy.parameter import get_parameter_value, parameter_value_to_python

from .common import CliError, CliNode, absolute_name, add_strategy_args

TYPE_NAMES = {ParameterType.PARAMETER_BOOL: "boolean", ParameterType.PARAMETER_INTEGER: "integer",
              ParameterType.PARAMETER_DOUBLE: "double", ParameterType.PARAMETER_STRING: "string",
              ParameterType.PARAMETER_BYTE_ARRAY: "byte array",
              ParameterType.PARAMETER_BOOL_ARRAY: "boolean array",
              ParameterType.PARAMETER_INTEGER_ARRAY: "integer array",
              ParameterType.PARAMETER_DOUBLE_ARRAY: "double array",
              ParameterType.PARAMETER_STRING_ARRAY: "string array",
              ParameterType.PARAMETER_NOT_SET: "not set"}
GET_LABELS = {ParameterType.PARAMETER_BOOL: "Boolean value is:",
              ParameterType.PARAMETER_INTEGER: "Integer value is:",
              ParameterType.PARAMETER_DOUBLE: "Double value is:",
              ParameterType.PARAMETER_STRING: "String value is:",
              ParameterType.PARAMETER_BYTE_ARRAY: "Byte values are:",
              ParameterType.PARAMETER_BOOL_ARRAY: "Boolean values are:",
              ParameterType.PARAMETER_INTEGER_ARRAY: "Integer values are:",
              ParameterType.PARAMETER_DOUBLE_ARRAY: "Double values are:",
              ParameterType.PARAMETER_STRING_ARRAY: "String values are:"}


def add_parser(sub):
    p = sub.add_parser("param", help="Various param related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    v.add_argument("node_name", nargs="?")
    v.add_argument("--filter", help="Filter parameter names by this regular expression")
    v.add_argument("--param-type", action="store_true", help="Print parameter types with "
                   "parameter names")
    add_strategy_args(v)
    v = verbs.add_parser("get")
    v.add_argument("node_name")
    v.add_argument("parameter_name")
    v.add_argument("--hide-type", action="store_true")
    add_strategy_args(v)
    v = verbs.add_parser("set")
    v.add_argument("node_name")
    v.add_argument("params_and_values", nargs="+", metavar="name value")
    add_strategy_args(v)
    v = verbs.add_parser("delete", help="Delete parameter")
    v.add_argument("node_name")
    v.add_argument("parameter_name")
    add_strategy_args(v)
    v = verbs.add_parser("describe")
    v.add_argument("node_name")
    v.add_argument("parameter_names", nargs="+")
    add_strategy_args(v)
    v = verbs.add_parser("dump")
    v.add_argument("node_name")
    add_strategy_args(v)
    v = verbs.add_parser("load")
    v.add_argument("node_name")
    v.add_argument("parameter_file")
    v.add_argument("--no-use-wildcard", action="store_true",
                   help="do not load the parameters of the '/**' section")
    add_strategy_args(v)
    for v in verbs.choices.values():  # (ros2param's on every verb; list: no --timeout)
        v.add_argument("--include-hidden-nodes", action="store_true",
                       help="Consider hidden nodes as well")
        if v.prog.split()[-1] != "list":
            v.add_argument("--timeout", metavar="N", type=int, default=None, help="Wait for "
                           "N seconds until node becomes available (default: what the daemon "
                           "knows, or 5 s of discovery without one)")
    p.set_defaults(func=main)


def _node(cli: CliNode, name: str, args=None) -> str:
    full = absolute_name(name)
    hidden = bool(getattr(args, "include_hidden_nodes", False))
    timeout = getattr(args, "timeout", None)
    if not cli.wait_for_node(full, 5.0 if timeout is None else timeout, hidden,
                             ask_again=timeout is not None):
        raise CliError("Node not found")
    return full


def _list_names(cli, node, timeout: float = 10.0):
    res = cli.call(ListParameters, f"{node}/list_parameters", ListParameters.Request(),
                   timeout=timeout)
    return sorted(res.result.names)


def _get(cli, node, names):
    return cli.call(GetParameters, f"{node}/get_parameters",
                    GetParameters.Request(names=names)).values


def main(args) -> int:
    with CliNode(args=args) as cli:
        cli.discover()
        if args.verb == "list":
            nodes = [_node(cli, args.node_name, args)] if args.node_name else \
                cli.node_names(hidden=args.include_hidden_nodes)
            for node in nodes:
                if args.node_name:
                    names = _list_names(cli, node)
                else:  # every node: one that does not answer is reported, the rest listed
                    try:
                        names = _list_names(cli, node, timeout=2.0)
                    except CliError:
                        print("Wait for service timed out waiting for parameter services "
                              f"for node {node}", file=sys.stderr)
                        continue
                if args.filter:
                    names = [n for n in names if re.match(args.filter, n)]
                if not args.node_name and names:  # the header only for all nodes, as ros2cli
                    print(f"{node}:")
                types = {}
                if args.param_type and names:
                    res = cli.call(DescribeParameters, f"{node}/describe_parameters",
                                   DescribeParameters.Request(names=names))
                    types = {d.name: TYPE_NAMES.get(d.type, "unknown") for d in res.descriptors}
                for name in names:
                    print(f"  {name} (type: {types[name]})" if args.param_type else f"  {name}")
            return 0
        node = _node(cli, args.node_name, args)
        if args.verb == "get":
            values = _get(cli, node, [args.parameter_name])
            if not values or values[0].type == ParameterType.PARAMETER_NOT_SET:
                raise CliError("Parameter not set")
            v = values[0]
            value = parameter_value_to_python(v)
            print(value if args.hide_type else f"{GET_LABELS[v.type]} {value}")
            return 0
        if args.verb == "set":
            pairs = args.params_and_values
            if len(pairs) % 2:
                raise CliError("Parameters must be provided as name/value pairs: "
                               f"name value [name value ...]. Got {len(pairs)} argument(s).")
            pairs = list(zip(pairs[::2], pairs[1::2], strict=True))
            return _set(cli, node, pairs)
        if args.verb == "delete":  # as ros2param: the value "not set" (the node may refuse)
            from rcl_interfaces.msg import ParameterValue
            res = cli.call(SetParameters, f"{node}/set_parameters", SetParameters.Request(
                parameters=[Parameter(name=args.parameter_name, value=ParameterValue(
                    type=ParameterType.PARAMETER_NOT_SET))]))
            r = res.results[0]
            msg = "Deleted parameter successfully" if r.successful else \
                "Deleting parameter failed"
            print(msg + (": " + r.reason if r.reason else ""),
                  file=sys.stdout if r.successful else sys.stderr)
            return 0
        if args.verb == "describe":
            res = cli.call(DescribeParameters, f"{node}/describe_parameters",
                           DescribeParameters.Request(names=args.parameter_names))
            for d in res.descriptors:
                _print_descriptor(d)
            return 0
        if args.verb == "dump":
            names = _list_names(cli, node)
            values = _get(cli, node, names)
            params: dict = {}
            for name, value in zip(names, values, strict=True):  # a.b.c: 1 -> a: {b: {c: 1}}
                *parents, leaf = name.split(".")
                level = params
                for part in parents:
                    level = level.setdefault(part, {})
                level[leaf] = parameter_value_to_python(value)
            # (ros2cli prints yaml.dump's text, its final newline and one more)
            print(yaml.dump({node: {"ros__parameters": params}}, default_flow_style=False))
            return 0
        if args.verb == "load":
            return _load(cli, node, args.parameter_file, not args.no_use_wildcard)
    return 0


def _set(cli, node, pairs) -> int:
    params = [Parameter(name=n, value=_parameter_value(v)) for n, v in pairs]
    res = cli.call(SetParameters, f"{node}/set_parameters", SetParameters.Request(
        parameters=params))
    multi = len(pairs) > 1
    for (name, _), r in zip(pairs, res.results, strict=True):
        msg = "Set parameter successful" if r.successful else "Setting parameter failed"
        if r.reason:
            msg += ": " + r.reason
        line = f"{name}: {msg}" if multi else msg
        print(line, file=sys.stdout if r.successful else sys.stderr)
    return 0


def _parameter_value(text: str):
    """ros2param's reading of a value (rclpy's get_parameter_value: the text as YAML,
    typed); what that leaves as no parameter type (a mapping '{}', '!!binary AA==', a YAML
    error other than a parse error) is the string as typed, as the function means to do
    (it put the mapping itself there, and the request failed with a TypeError traceback)."""
    try:
        value = get_parameter_value(string_value=text)
    except yaml.YAMLError:
        value = None
    if value is None or (value.type == ParameterType.PARAMETER_STRING
                         and not isinstance(value.string_value, str)):
        value = get_parameter_value(string_value=yaml.safe_dump(text))  # (quoted)
        value.string_value = text
    return value


def _load(cli, node, path, use_wildcard: bool = True) -> int:
    """As ros2param's load: the node's sections of the file (its own, and those whose
    wildcard matches it unless told not to), nested names flattened to a.b.c by rclpy's
    own reader, set in one call, one line per parameter."""
    from rclpy.parameter import parameter_dict_from_yaml_file
    try:
        with open(path, "rb") as f:
            doc = yaml.safe_load(f.read(1 << 24).decode("utf-8"))
    except OSError as exc:
        raise CliError(f"cannot read {path}: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, ValueError):
        raise CliError(f"{path} is not a text (YAML) parameter file") from None
    except yaml.YAMLError as exc:
        raise CliError(f"{path} is not valid YAML: {' '.join(str(exc).split())}") from None
    if not isinstance(doc, dict) or not all(
            isinstance(v, dict) and isinstance(v.get("ros__parameters"), dict)
            for v in doc.values()):
        raise CliError(f"{path} is not a parameter file (expected a mapping "
                       "'<node>: {ros__parameters: {...}}')")
    sections = _sections_for(doc, node, use_wildcard)
    if not sections:
        raise CliError(f"Param file does not contain parameters for {node}, only for nodes: "
                       f"{list(doc)}")
    merged: dict = {}
    for key in sections:  # (the wildcard ones first: the node's own replace theirs)
        merged.update(doc[key]["ros__parameters"])
    import tempfile
    with tempfile.NamedTemporaryFile("w", suffix=".yaml") as one:
        yaml.safe_dump({node: {"ros__parameters": merged}}, one, sort_keys=False)
        one.flush()
        try:
            params = list(parameter_dict_from_yaml_file(one.name).values())
        except (RuntimeError, TypeError, ValueError, AttributeError) as exc:
            raise CliError(f"{path}: {' '.join(str(exc).split())}") from None
    if not params:
        raise CliError(f"Param file does not contain parameters for {node}")
    res = cli.call(SetParameters, f"{node}/set_parameters",
                   SetParameters.Request(parameters=params))
    for param, r in zip(params, res.results, strict=True):
        msg = f"Set parameter {param.name} {'successful' if r.successful else 'failed'}"
        if r.reason:
            msg += ": " + r.reason
        print(msg, file=sys.stdout if r.successful else sys.stderr)
    return 0


def _sections_for(doc: dict, node: str, use_wildcard: bool) -> list[str]:
    """The file's sections that are the node's, as rcl matches a node to them: its full
    name (with or without the leading '/'), and with use_wildcard the patterns ('/**'
    any number of name tokens, '*' one); wildcard sections first, then its own, each in
    file order. (ros2param of Jazzy sets every section of the file on the node, another
    node's too: ros2cli #863; the later ros2param loads only the node's.)"""
    own, matched = [], []
    for key in doc:
        name = absolute_name(str(key))
        if name == node:
            own.append(key)
        elif use_wildcard and "*" in name:
            pattern = "".join("(/[^/]+)*" if t == "**" else "/[^/]+" if t == "*" else
                              "/" + re.escape(t) for t in name.strip("/").split("/"))
            if re.fullmatch(pattern, node):
                matched.append(key)
    return matched + own


def _print_descriptor(d) -> None:
    print("Parameter name:", d.name)
    print("  Type:", TYPE_NAMES.get(d.type, "unknown"))
    if d.description:
        print("  Description:", d.description)
    print("  Constraints:")
    if d.read_only:
        print("    Read only: true")
    ranges = list(d.floating_point_range) + list(d.integer_range)
    if ranges:
        print("    Min value:", ranges[0].from_value)
        print("    Max value:", ranges[0].to_value)
        if ranges[0].step:
            print("    Step:", ranges[0].step)
    if d.additional_constraints:
        print("    Additional constraints:", d.additional_constraints)
