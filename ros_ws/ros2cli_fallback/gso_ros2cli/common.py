"""Shared pieces of the fallback: a hidden CLI node, type lookup, generic
message <-> YAML by introspection (any message type, no hand-picked list)."""

from __future__ import annotations

import array
import importlib
import os
import sys
import time
from collections import OrderedDict

import yaml

from gso_msgs_py.stops import on_stop, raise_interrupt

from .errors import CliError  # noqa: F401 - the verbs' error, re-exported


def add_strategy_args(parser) -> None:
    """ros2cli's node-strategy options of a verb that looks at the graph."""
    parser.add_argument("--spin-time", type=float, default=None,
                        help="Spin time in seconds to wait for discovery (there is no "
                             "daemon: at least this long, and until the graph is stable)")
    parser.add_argument("-s", "--use-sim-time", action="store_true",
                        help="Enable ROS simulation time")
    parser.add_argument("--no-daemon", action="store_true",
                        help="Do not spawn nor use an already running daemon")


class CliNode:
    """A hidden node (name starts with '_') for one command; `args` may carry ros2cli's
    strategy options (--spin-time, --use-sim-time). The node (and rclpy) starts when it
    is first needed: a list the daemon answers never loads rclpy (0.4 -> 0.1 s)."""

    def __init__(self, name: str = "ros2cli", args=None):
        self.name = name  # the node is _<name>_<pid> (ros2cli's: _ros2cli_<pid>, every verb)
        self.args = args
        self.spin_time = getattr(args, "spin_time", None)
        self.graph = None  # the daemon's answer, when one is used
        self._node = None
        # Ctrl-C and SIGTERM end a command cleanly (KeyboardInterrupt -> exit 0)
        on_stop(raise_interrupt)

    @property
    def node(self):
        return self._start()

    def _start(self):
        """The command's node (and its executor), made on the first call."""
        if self._node is None:
            import rclpy
            from rclpy.executors import SingleThreadedExecutor
            from rclpy.signals import SignalHandlerOptions

            from gso_msgs_py.dds import use_loopback_profile
            use_loopback_profile()
            rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
            node = rclpy.create_node(getattr(self.args, "pub_node_name", None)
                                     or f"_{self.name}_{os.getpid()}",
                                     start_parameter_services=False)
            if getattr(self.args, "use_sim_time", False):
                from rclpy.parameter import Parameter
                node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
            self.executor = SingleThreadedExecutor()
            self.executor.add_node(node)
            self._node = node
        return self._node

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self._start()
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def discover(self, minimum: float = 0.6, maximum: float = 6.0, own: bool = True) -> None:
        """No daemon to ask: spin until the graph has been unchanged for 0.4 s (at least
        0.6 s, or --spin-time; participants announce themselves every 0.25 s). A graph
        without any other node does not count as settled (a busy machine can take seconds
        to discover a participant): then it waits up to `maximum`."""
        if self.spin_time is not None:
            minimum, maximum = self.spin_time, max(maximum, self.spin_time)
        from . import daemon
        if self.spin_time is None:  # (--spin-time: ros2cli then discovers directly too)
            self.graph = daemon.graph(self.args)
        if self.graph is not None:
            if not own:  # the answer is the daemon's alone (lists, types)
                return
            # the daemon knows the graph; this node needs to see at least its nodes for
            # what it asks itself (endpoint QoS, counts, service calls)
            want = set(self.node_names())
            self.spin_until(lambda: want <= set(self._own_node_names()), maximum)
            return
        start = last_change = time.monotonic()
        seen = None
        self._start()  # no daemon: this node discovers
        while time.monotonic() - start < maximum:
            self.executor.spin_once(timeout_sec=0.02)
            now_seen = (tuple(self.node_names()), len(self.node.get_topic_names_and_types()),
                        len(self.node.get_service_names_and_types()))
            if now_seen != seen or not now_seen[0]:
                seen, last_change = now_seen, time.monotonic()
            elif (time.monotonic() - start >= minimum
                  and time.monotonic() - last_change >= 0.4):
                return

    def topic_names_and_types(self) -> list:
        return [tuple(t) for t in self.graph["topics"]] if self.graph is not None \
            else self.node.get_topic_names_and_types()

    def endpoint_counter(self, side: str):
        """topic -> how many "publishers" / "subscribers" it has: the daemon's counts (its
        own node among them, as ros2cli's daemon counts), or this command's node's."""
        if self.graph is not None and side in self.graph:
            counts = self.graph[side]
            return lambda topic: counts.get(topic, 0)
        return (self.node.count_publishers if side == "publishers"
                else self.node.count_subscribers)

    def service_names_and_types(self) -> list:
        return [tuple(t) for t in self.graph["services"]] if self.graph is not None \
            else self.node.get_service_names_and_types()

    def node_names(self, unique: bool = True, hidden: bool = False) -> list[str]:
        """Full names of the nodes in the graph, sorted; unique=False keeps a name as often
        as nodes carry it (two nodes of one name); hidden: also names starting with _."""
        pairs = self.graph["nodes"] if self.graph is not None else \
            self.node.get_node_names_and_namespaces()
        return self._names(pairs, unique, hidden)

    def _own_node_names(self) -> list[str]:
        return self._names(self.node.get_node_names_and_namespaces())

    @staticmethod
    def _names(pairs, unique: bool = True, hidden: bool = False) -> list[str]:
        out = [("" if ns == "/" else ns) + "/" + name for name, ns in pairs
               if hidden or not name.startswith("_")]
        return sorted(set(out)) if unique else sorted(out)

    def wait_for_node(self, full_name: str, timeout: float = 5.0, hidden: bool = False,
                      ask_again: bool = False) -> bool:
        """hidden: a node whose name starts with '_' counts too (--include-hidden-nodes).
        With a daemon its settled graph answers at once, unless ask_again (--timeout
        given): then it is asked until the node is there or the time is up."""
        if self.graph is not None:
            from . import daemon
            end = time.monotonic() + (timeout if ask_again else 0.0)
            while full_name not in self.node_names(hidden=hidden):
                if time.monotonic() >= end:
                    return False
                time.sleep(0.2)
                answer = daemon.ask({"call": "graph"})  # (as it is now, settled or not)
                if answer is not None and "nodes" in answer:
                    self.graph = answer
            if ask_again:  # (this node must see it too, for the calls it makes)
                self.spin_until(lambda: full_name in self._own_node_names(), timeout)
            return True
        return self.spin_until(lambda: full_name in self.node_names(hidden=hidden), timeout)

    def call(self, srv_type, service: str, request, timeout: float | None = 10.0):
        client = self.node.create_client(srv_type, service)
        if not self.spin_until(client.service_is_ready, 5.0):
            raise CliError(f"Service '{service}' not available")
        future = client.call_async(request)
        if not self.spin_until(future.done, timeout if timeout is not None else 1e9):
            raise CliError(f"Timed out waiting for '{service}'")
        return future.result()

    def close(self) -> None:
        if self._node is None:
            return
        import rclpy
        self.executor.shutdown()
        self._node.destroy_node()
        rclpy.try_shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def hidden(name: str) -> bool:
    """ros2cli hides names with a component starting with '_' (e.g. our CLI node)."""
    return any(part.startswith("_") for part in name.split("/"))


def absolute_name(name: str) -> str:
    """A node, topic or service name as given, or relative: with its leading '/'."""
    return name if name.startswith("/") else "/" + name


def get_interface(name: str, kind: str = "msg"):
    """'sensor_msgs/msg/JointState' (or 'sensor_msgs/JointState') -> the class."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    word = {"msg": "message", "srv": "service", "action": "action"}.get(kind, kind)
    if len(parts) != 3 or not all(parts):
        raise CliError(f"The passed {word} type is invalid")
    pkg, sub, typ = parts
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
        return getattr(module, typ)
    except (ImportError, AttributeError):
        raise CliError(f"The passed {word} type is invalid") from None


def type_name(cls) -> str:
    module = cls.__module__.split(".")
    return f"{module[0]}/{module[1]}/{cls.__name__}"


def _type_name(t) -> str:
    """A rosidl field type as rosidl_runtime_py names it in --no-arr summaries."""
    from rosidl_parser import definition as d
    if isinstance(t, d.BasicType):
        return t.typename
    if isinstance(t, (d.UnboundedString, d.BoundedString)):
        return "string"
    if isinstance(t, (d.UnboundedWString, d.BoundedWString)):
        return "wstring"
    if isinstance(t, d.NamespacedType):
        return "/".join([*t.namespaces, t.name])
    return "unknown"


def _abbreviated(value, field_type) -> str:
    from rosidl_parser import definition as d
    name = _type_name(field_type.value_type)
    if isinstance(field_type, d.Array):
        return f"<array type: {name}[{field_type.size}]>"
    if isinstance(field_type, d.BoundedSequence):
        return f"<sequence type: {name}[{field_type.maximum_size}], length: {len(value)}>"
    if isinstance(field_type, d.UnboundedSequence):
        return f"<sequence type: {name}, length: {len(value)}>"
    return "unknown"


def to_ordered(value, truncate_length=None, no_arr=False, no_str=False, field_type=None):
    """A message as nested OrderedDicts and lists, in field order - as rosidl_runtime_py's
    message_to_ordereddict (truncate_length, no_arr, no_str)."""
    kw = {"truncate_length": truncate_length, "no_arr": no_arr, "no_str": no_str}
    if hasattr(value, "get_fields_and_field_types"):
        out = OrderedDict()
        slots = getattr(value, "SLOT_TYPES", None)
        for i, field in enumerate(value.get_fields_and_field_types()):
            out[field] = to_ordered(getattr(value, field), field_type=slots[i] if slots
                                    else None, **kw)
        return out
    if isinstance(value, bytes):
        text = "".join(chr(c) for c in value)
        return text[:truncate_length] + "..." if truncate_length is not None and \
            len(value) > truncate_length else text
    if isinstance(value, str):
        if no_str:
            return f"<string length: <{len(value)}>>"
        if truncate_length is not None and len(value) > truncate_length:
            return value[:truncate_length] + "..."
        return value
    if _is_sequence(value):
        if no_arr and field_type is not None:
            return _abbreviated(value, field_type)
        items = [v.item() if hasattr(v, "item") and not hasattr(
            v, "get_fields_and_field_types") else v for v in value]
        if truncate_length is not None and len(items) > truncate_length:
            return [to_ordered(v, **kw) for v in items[:truncate_length]] + ["..."]
        return [to_ordered(v, **kw) for v in items]
    np = sys.modules.get("numpy")
    if np is not None and isinstance(value, np.generic):
        return value.item()
    return value


def _is_sequence(value) -> bool:
    """A list-like field value: list, tuple, array.array or a NumPy array (NumPy is not
    imported for this: a value can only be one if NumPy is loaded)."""
    np = sys.modules.get("numpy")
    return isinstance(value, (list, tuple, array.array)) or (
        np is not None and isinstance(value, np.ndarray))


class _Dumper(yaml.SafeDumper):
    pass


# (a message is a mapping whose style the emitter picks - block, unless inside a flow
# sequence - as rosidl_runtime_py represents it; lists follow default_flow_style)
_Dumper.add_representer(OrderedDict, lambda d, data: yaml.nodes.MappingNode(
    "tag:yaml.org,2002:map", [(d.represent_data(k), d.represent_data(v))
                              for k, v in data.items()]))


def to_yaml(value, truncate_length=None, no_arr=False, no_str=False,
            flow_style=False) -> str:
    """YAML as ros2cli prints it (block style unless flow_style, no line wrapping)."""
    return yaml.dump(to_ordered(value, truncate_length, no_arr, no_str), Dumper=_Dumper,
                     default_flow_style=flow_style, allow_unicode=True, width=sys.maxsize,
                     sort_keys=False)


def to_csv(value, truncate_length=None, no_arr=False, no_str=False) -> str:
    """A message as rosidl_runtime_py's message_to_csv: its fields in order, a list as its
    items (an empty list: an empty field), a message as its own fields, all by commas."""
    kw = {"truncate_length": truncate_length, "no_arr": no_arr, "no_str": no_str}

    def one(v, field_type=None) -> str:
        if _is_sequence(v):
            if no_arr and field_type is not None:
                return _abbreviated(v, field_type)
            out = []
            for i, item in enumerate(v):
                if truncate_length is not None and i >= truncate_length:
                    out.append("...")
                    break
                out.append(one(item))
            return ",".join(out)
        if hasattr(v, "get_fields_and_field_types"):
            return to_csv(v, **kw)
        if isinstance(v, str) and no_str:
            return f"<string length: <{len(v)}>>"
        if isinstance(v, (str, bytes)) and truncate_length is not None and \
                len(v) > truncate_length:
            v = v[:truncate_length] + (b"..." if isinstance(v, bytes) else "...")
        return str(v)
    return ",".join(one(getattr(value, f), t) for f, t in zip(
        value.get_fields_and_field_types(), value.SLOT_TYPES, strict=True))


def fill(msg, values, now=None) -> None:
    """Set a message's fields from a dict (as `ros2 topic pub` takes YAML). With `now`
    (a function giving builtin_interfaces/Time): 'auto' for a std_msgs/Header field sets
    its stamp to now, 'now' for a Time field sets it to now (ros2cli's expansions)."""
    if values is None:
        return
    if not isinstance(values, dict):
        raise CliError(f"expected a mapping for {type(msg).__name__}, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        if key not in fields:
            raise CliError(f"{type(msg).__name__} has no field '{key}'")
        current = getattr(msg, key)
        if now is not None and value == "auto" and fields[key] == "std_msgs/Header":
            current.stamp = now()
            continue
        if now is not None and value == "now" and fields[key] == "builtin_interfaces/Time":
            setattr(msg, key, now())
            continue
        if hasattr(current, "get_fields_and_field_types"):
            fill(current, value, now)
            continue
        try:
            # as rosidl_runtime_py converts: a value of another type goes through the
            # field's type (bool('yes') is True, int('3') is 3)
            if isinstance(current, array.array):
                value = array.array(current.typecode, value)
            elif type(current).__module__ == "numpy":
                import numpy
                value = numpy.array(value, dtype=current.dtype)
            elif type(value) is not type(current) and isinstance(current, (bool, int, float,
                                                                            str, bytes)):
                value = type(current)(value)
            setattr(msg, key, value)
        except (TypeError, ValueError, AssertionError) as exc:
            raise CliError(f"Failed to populate field '{key}': {exc}") from None


def matching_qos(publishers: list[tuple[bool, bool]], depth: int,
                 reliable_if_none: bool):
    """The QoS that matches every publisher, from each one's (reliable, transient local):
    reliable only if every publisher is, transient local (latched) likewise; with no
    publisher, reliable_if_none decides (volatile). Used for live endpoints (ros2cli's
    rule) and for a bag's recorded offers (rosbag2 play's)."""
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    every = bool(publishers)
    reliable = all(r for r, _ in publishers) if every else reliable_if_none
    latched = every and all(t for _, t in publishers)
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def qos_for_topic(node, topic: str, depth: int = 10):
    """A QoS that matches every publisher (as ros2cli adapts it; none: best effort)."""
    from rclpy.qos import DurabilityPolicy, ReliabilityPolicy
    return matching_qos([(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE,
                          i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL)
                         for i in node.get_publishers_info_by_topic(topic)], depth, False)


def topic_type(cli: CliNode, topic: str, timeout: float = 2.0):
    found = {}

    def look():
        for name, types in cli.topic_names_and_types():
            if name == topic and types:
                found["t"] = types[0]
                return True
        return False
    if not cli.spin_until(look, timeout):
        return None
    return found["t"]
