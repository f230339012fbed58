"""Shared pieces of the fallback: a hidden CLI node, type lookup, generic
message <-> YAML by introspection (any message type, no hand-picked list)."""

from __future__ import annotations

import array
import importlib
import os
import signal
import sys
import time
from collections import OrderedDict

import numpy as np
import rclpy
import yaml
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.signals import SignalHandlerOptions

from gso_msgs_py.dds import use_loopback_profile
from gso_msgs_py.node_main import STOP_SIGNALS


def _interrupt(signum, frame):
    raise KeyboardInterrupt


class CliError(Exception):
    """Printed to stderr; the command exits 1 (as ros2cli does with a returned string)."""


class CliNode:
    """A hidden node (name starts with '_') for one command."""

    def __init__(self, name: str = "ros2cli"):
        # Ctrl-C and SIGTERM end a command cleanly (KeyboardInterrupt -> exit 0)
        use_loopback_profile()
        rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
        for sig in STOP_SIGNALS:
            signal.signal(sig, _interrupt)
        self.node = rclpy.create_node(f"_{name}_fallback_{os.getpid()}",
                                      start_parameter_services=False)
        self.executor = SingleThreadedExecutor()
        self.executor.add_node(self.node)

    def spin_until(self, predicate, timeout: float) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.02)
        return bool(predicate())

    def spin_for(self, seconds: float) -> None:
        self.spin_until(lambda: False, seconds)

    def discover(self, minimum: float = 1.5, maximum: float = 6.0) -> None:
        """No daemon to ask: spin until the graph has been unchanged for 0.7 s (at least
        1.5 s). A graph without any other node does not count as settled (a busy machine
        can take seconds to discover a participant): then it waits up to `maximum`."""
        start = last_change = time.monotonic()
        seen = None
        while time.monotonic() - start < maximum:
            self.executor.spin_once(timeout_sec=0.02)
            now_seen = (tuple(self.node_names()), len(self.node.get_topic_names_and_types()),
                        len(self.node.get_service_names_and_types()))
            if now_seen != seen or not now_seen[0]:
                seen, last_change = now_seen, time.monotonic()
            elif (time.monotonic() - start >= minimum
                  and time.monotonic() - last_change >= 0.7):
                return

    def node_names(self) -> list[str]:
        out = []
        for name, ns in self.node.get_node_names_and_namespaces():
            if name.startswith("_"):
                continue
            out.append(("" if ns == "/" else ns) + "/" + name)
        return sorted(set(out))

    def wait_for_node(self, full_name: str, timeout: float = 5.0) -> bool:
        return self.spin_until(lambda: full_name in self.node_names(), timeout)

    def call(self, srv_type, service: str, request, timeout: float | None = 10.0):
        client = self.node.create_client(srv_type, service)
        if not self.spin_until(client.service_is_ready, 5.0):
            raise CliError(f"Service '{service}' not available")
        future = client.call_async(request)
        if not self.spin_until(future.done, timeout if timeout is not None else 1e9):
            raise CliError(f"Timed out waiting for '{service}'")
        return future.result()

    def close(self) -> None:
        self.executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def hidden(name: str) -> bool:
    """ros2cli hides names with a component starting with '_' (e.g. our CLI node)."""
    return any(part.startswith("_") for part in name.split("/"))


def absolute_node_name(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def get_interface(name: str, kind: str = "msg"):
    """'sensor_msgs/msg/JointState' (or 'sensor_msgs/JointState') -> the class."""
    parts = name.split("/")
    if len(parts) == 2:
        parts = [parts[0], kind, parts[1]]
    if len(parts) != 3 or not all(parts):
        raise CliError(f"The passed {kind} type is invalid")
    pkg, sub, typ = parts
    try:
        module = importlib.import_module(f"{pkg}.{sub}")
        return getattr(module, typ)
    except (ImportError, AttributeError):
        raise CliError(f"The passed {kind} type is invalid") from None


def type_name(cls) -> str:
    module = cls.__module__.split(".")
    return f"{module[0]}/{module[1]}/{cls.__name__}"


def to_ordered(value):
    """A message as nested OrderedDicts and lists, in field order."""
    if hasattr(value, "get_fields_and_field_types"):
        out = OrderedDict()
        for field in value.get_fields_and_field_types():
            out[field] = to_ordered(getattr(value, field))
        return out
    if isinstance(value, (array.array, np.ndarray)):
        return [v.item() if hasattr(v, "item") else v for v in value]
    if isinstance(value, (list, tuple)):
        return [to_ordered(v) for v in value]
    if isinstance(value, bytes):
        return list(value)
    if isinstance(value, np.generic):
        return value.item()
    return value


class _Dumper(yaml.SafeDumper):
    pass


_Dumper.add_representer(OrderedDict, lambda d, data: d.represent_mapping(
    "tag:yaml.org,2002:map", data.items()))


def to_yaml(value) -> str:
    """YAML as ros2cli prints it (block style, no line wrapping)."""
    return yaml.dump(to_ordered(value), Dumper=_Dumper, default_flow_style=False,
                     allow_unicode=True, width=sys.maxsize, sort_keys=False)


def to_csv(value) -> str:
    flat: list[str] = []

    def walk(v):
        if isinstance(v, dict):
            for x in v.values():
                walk(x)
        elif isinstance(v, list):
            for x in v:
                walk(x)
        else:
            flat.append(str(v))
    walk(to_ordered(value))
    return ",".join(flat)


def fill(msg, values) -> None:
    """Set a message's fields from a dict (as `ros2 topic pub` takes YAML)."""
    if values is None:
        return
    if not isinstance(values, dict):
        raise CliError(f"expected a mapping for {type(msg).__name__}, got {values!r}")
    fields = msg.get_fields_and_field_types()
    for key, value in values.items():
        if key not in fields:
            raise CliError(f"{type(msg).__name__} has no field '{key}'")
        current = getattr(msg, key)
        if hasattr(current, "get_fields_and_field_types"):
            fill(current, value)
        else:
            try:
                setattr(msg, key, value)
            except (TypeError, ValueError, AssertionError) as exc:
                raise CliError(f"Failed to populate field '{key}': {exc}") from None


def qos_for_topic(node, topic: str, depth: int = 10) -> QoSProfile:
    """A QoS that matches every publisher (as ros2cli adapts it)."""
    infos = node.get_publishers_info_by_topic(topic)
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = bool(infos) and all(
        i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable and infos
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


def topic_type(cli: CliNode, topic: str, timeout: float = 2.0):
    found = {}

    def look():
        for name, types in cli.node.get_topic_names_and_types():
            if name == topic and types:
                found["t"] = types[0]
                return True
        return False
    if not cli.spin_until(look, timeout):
        return None
    return found["t"]
