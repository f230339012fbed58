"""ros2 topic list|echo|hz|info|pub"""

from __future__ import annotations

import math
import time

import yaml
from rclpy.qos import QoSProfile, ReliabilityPolicy

from .common import (
    CliError,
    CliNode,
    fill,
    get_interface,
    hidden,
    qos_for_topic,
    to_csv,
    to_ordered,
    to_yaml,
    topic_type,
)


def add_parser(sub):
    p = sub.add_parser("topic", help="Various topic related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    v.add_argument("-t", "--show-types", action="store_true")
    v = verbs.add_parser("echo")
    v.add_argument("topic_name")
    v.add_argument("message_type", nargs="?")
    v.add_argument("--once", action="store_true")
    v.add_argument("--field")
    v.add_argument("--csv", action="store_true")
    v.add_argument("--timeout", type=float, help="give up after this many seconds")
    v = verbs.add_parser("hz")
    v.add_argument("topic_name")
    v.add_argument("-w", "--window", type=int, default=10000)
    v.add_argument("--duration", type=float, help="stop after this many seconds")
    v = verbs.add_parser("info")
    v.add_argument("topic_name")
    v = verbs.add_parser("pub")
    v.add_argument("topic_name")
    v.add_argument("message_type")
    v.add_argument("values", nargs="?", default="{}")
    v.add_argument("-r", "--rate", type=float, default=1.0)
    v.add_argument("-1", "--once", action="store_true")
    v.add_argument("-t", "--times", type=int, default=0)
    v.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                   help="wait for this many matching subscriptions (default 1 with --once "
                        "or --times, else 0); at most 10 s")
    p.set_defaults(func=main)


def _topic(name: str) -> str:
    return name if name.startswith("/") else "/" + name


def main(args) -> int:
    with CliNode("topic") as cli:
        cli.discover()
        return {"list": _list, "echo": _echo, "hz": _hz, "info": _info,
                "pub": _pub}[args.verb](cli, args)


def _list(cli, args) -> int:
    for name, types in sorted(cli.node.get_topic_names_and_types()):
        if hidden(name):
            continue
        print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _resolve(cli, args):
    topic = _topic(args.topic_name)
    tname = getattr(args, "message_type", None) or topic_type(cli, topic)
    if tname is None:
        raise CliError(f"Could not determine the type for the passed topic '{topic}'")
    return topic, get_interface(tname)


def _field(msg, path):
    value = msg
    for part in path.split("."):
        if not hasattr(value, part):
            raise CliError(f"Invalid field '{path}': '{part}' not found")
        value = getattr(value, part)
    return value


def _echo(cli, args) -> int:
    topic, cls = _resolve(cli, args)
    if args.field:
        _field(cls(), args.field)  # fail early on a bad field
    done = {"n": 0}

    def on_msg(msg):
        value = _field(msg, args.field) if args.field else msg
        if args.csv:
            print(to_csv(value), flush=True)
        elif hasattr(value, "get_fields_and_field_types"):
            print(to_yaml(value), end="---\n", flush=True)
        else:
            text = yaml.safe_dump(to_ordered(value), default_flow_style=False)
            print(text.removesuffix("...\n"), end="---\n", flush=True)
        done["n"] += 1
    cli.node.create_subscription(cls, topic, on_msg, qos_for_topic(cli.node, topic))
    end = time.monotonic() + (args.timeout if args.timeout else math.inf)
    while time.monotonic() < end and not (args.once and done["n"]):
        cli.executor.spin_once(timeout_sec=0.05)
    return 0 if (done["n"] or not args.once) else 1


def _hz(cli, args) -> int:
    topic, cls = _resolve(cli, args)
    stamps: list[float] = []
    cli.node.create_subscription(cls, topic, lambda _m: stamps.append(time.monotonic()),
                                 qos_for_topic(cli.node, topic, depth=100))
    end = time.monotonic() + (args.duration if args.duration else math.inf)
    next_report = time.monotonic() + 1.0
    while time.monotonic() < end:
        cli.executor.spin_once(timeout_sec=0.01)
        if time.monotonic() >= next_report:
            next_report += 1.0
            window = stamps[-args.window:]
            if len(window) < 2:
                print("no new messages")
                continue
            gaps = [b - a for a, b in zip(window, window[1:], strict=False)]
            mean = sum(gaps) / len(gaps)
            std = math.sqrt(sum((g - mean) ** 2 for g in gaps) / len(gaps))
            print(f"average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: "
                  f"{max(gaps):.3f}s std dev: {std:.5f}s window: {len(window)}", flush=True)
    return 0


def _info(cli, args) -> int:
    topic = _topic(args.topic_name)
    types = dict(cli.node.get_topic_names_and_types()).get(topic)
    if not types:
        raise CliError(f"Unknown topic '{topic}'")
    print(f"Type: {', '.join(types)}")
    print(f"Publisher count: {cli.node.count_publishers(topic)}")
    print(f"Subscription count: {cli.node.count_subscribers(topic)}")
    return 0


def _pub(cli, args) -> int:
    topic = _topic(args.topic_name)
    cls = get_interface(args.message_type)
    msg = cls()
    try:
        values = yaml.safe_load(args.values)
    except yaml.YAMLError as exc:
        raise CliError(f"the passed value needs to be a dictionary in YAML format: {exc}") from None
    fill(msg, values)
    pub = cli.node.create_publisher(cls, topic, QoSProfile(
        depth=10, reliability=ReliabilityPolicy.RELIABLE))
    times = 1 if args.once else args.times
    print("publisher: beginning loop")
    count = 0
    wait = args.wait_matching_subscriptions
    if wait is None:
        wait = 1 if times else 0
    if wait:
        cli.spin_until(lambda: pub.get_subscription_count() >= wait, 10.0)
    while True:
        count += 1
        pub.publish(msg)
        print(f"publishing #{count}: {msg}\n", flush=True)
        if times and count >= times:
            cli.spin_for(0.3)  # let reliable delivery finish before leaving
            return 0
        cli.spin_for(1.0 / args.rate)
