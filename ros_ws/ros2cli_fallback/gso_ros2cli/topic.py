"""ros2 topic list|echo|hz|bw|delay|find|info|type|pub"""

from __future__ import annotations

import math
import sys
import time

import yaml

from .common import (
    CliError,
    CliNode,
    absolute_name,
    add_strategy_args,
    fill,
    get_interface,
    hidden,
    qos_for_topic,
    to_csv,
    to_yaml,
    topic_type,
)


def add_parser(sub):
    p = sub.add_parser("topic", help="Various topic related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    v.add_argument("-t", "--show-types", action="store_true")
    v.add_argument("-c", "--count-topics", action="store_true",
                   help="Only display the number of topics discovered")
    v.add_argument("--include-hidden-topics", action="store_true")
    v.add_argument("-v", "--verbose", action="store_true",
                   help="List full details about each topic")
    add_strategy_args(v)
    v = verbs.add_parser("find", help="Output a list of available topics of a given type")
    v.add_argument("topic_type")
    v.add_argument("-c", "--count-topics", action="store_true",
                   help="Only display the number of topics discovered")
    v.add_argument("--include-hidden-topics", action="store_true")
    add_strategy_args(v)
    v = verbs.add_parser("echo")
    v.add_argument("topic_name")
    v.add_argument("message_type", nargs="?")
    _qos_args(v)
    v.add_argument("--once", action="store_true")
    v.add_argument("--field")
    v.add_argument("--csv", action="store_true")
    v.add_argument("--full-length", "-f", action="store_true")
    v.add_argument("--truncate-length", "-l", type=int, default=128)
    v.add_argument("--no-arr", action="store_true", help="Don't print array fields of messages")
    v.add_argument("--no-str", action="store_true", help="Don't print string fields of messages")
    v.add_argument("--flow-style", action="store_true",
                   help="Print collections in the flow style (not available with csv format)")
    v.add_argument("--no-lost-messages", action="store_true",
                   help="Don't report when a message is lost")
    v.add_argument("--raw", action="store_true", help="Echo the raw binary representation")
    v.add_argument("--filter", dest="filter_expr", help="Python expression to filter "
                   "messages that are printed; it can use Python builtins and m (the message)")
    v.add_argument("--include-message-info", "-i", action="store_true",
                   help="Shows the associated message info.")
    v.add_argument("--timeout", type=float, help="give up after this many seconds")
    add_strategy_args(v)
    v = verbs.add_parser("type", help="Print a topic's type")
    v.add_argument("topic_name")
    add_strategy_args(v)
    v = verbs.add_parser("hz")
    v.add_argument("topic_name")
    v.add_argument("-w", "--window", type=_positive, default=10000)
    v.add_argument("--filter", dest="filter_expr", help="only measure messages matching the "
                   "specified Python expression (of m, the message)")
    v.add_argument("--wall-time", action="store_true", help="calculates rate using wall "
                   "time (with -s: when the clock is not published during simulation)")
    v.add_argument("--duration", type=float, help="stop after this many seconds")
    add_strategy_args(v)
    v = verbs.add_parser("bw", help="Display bandwidth used by topic")
    v.add_argument("topic_name")
    v.add_argument("-w", "--window", type=_positive, default=100, help="maximum window "
                   "size, in # of messages, for calculating rate (default: 100)")
    v.add_argument("--duration", type=float, help="stop after this many seconds")
    add_strategy_args(v)
    v = verbs.add_parser("delay", help="Display delay of topic from timestamp in header")
    v.add_argument("topic_name")
    v.add_argument("-w", "--window", type=_positive, default=10000,
                   help="window size, in # of messages, for calculating rate (default: 10000)")
    v.add_argument("--duration", type=float, help="stop after this many seconds")
    add_strategy_args(v)
    v = verbs.add_parser("info")
    v.add_argument("topic_name")
    v.add_argument("-v", "--verbose", action="store_true",
                   help="Prints detailed information like the node name, node namespace, "
                        "topic type, GUID and QoS Profile of the publishers and subscribers")
    add_strategy_args(v)
    v = verbs.add_parser("pub")
    v.add_argument("topic_name")
    v.add_argument("message_type")
    v.add_argument("values", nargs="?", default="{}")
    v.add_argument("--stdin", action="store_true", help="Read values from standard input")
    v.add_argument("-r", "--rate", type=float, default=1.0)
    v.add_argument("-1", "--once", action="store_true")
    v.add_argument("-t", "--times", type=int, default=0)
    v.add_argument("-w", "--wait-matching-subscriptions", type=int, default=None,
                   help="wait for this many matching subscriptions (default 1 with --once "
                        "or --times, else 0)")
    v.add_argument("--max-wait-time-secs", type=float, default=None,
                   help="wait at most this long for the matching subscriptions, then "
                        "publish (default: no limit)")
    v.add_argument("--keep-alive", type=float, default=0.1,
                   help="seconds the publisher stays after the last message (--once, -t)")
    v.add_argument("-p", "--print", type=int, default=1, dest="print_nth",
                   help="print every N-th published message (0: none)")
    v.add_argument("-n", "--node-name", default=None, dest="pub_node_name",
                   help="name of the publishing node (default: a hidden one)")
    _qos_args(v)
    add_strategy_args(v)
    p.set_defaults(func=main)


# rclpy's short keys of the presets and policies, written out so that building the parser
# does not load rclpy (tests/test_cli.py checks them against rclpy's)
QOS_CHOICES = {
    "profile": ("unknown", "default", "system_default", "sensor_data", "services_default",
                "parameters", "parameter_events", "action_status_default", "best_available"),
    "history": ("system_default", "keep_last", "keep_all", "unknown"),
    "reliability": ("system_default", "reliable", "best_effort", "unknown", "best_available"),
    "durability": ("system_default", "transient_local", "volatile", "unknown",
                   "best_available")}


def _positive(text: str) -> int:
    value = int(text)
    if value <= 0:
        import argparse
        raise argparse.ArgumentTypeError("value must be positive")
    return value


def _qos_args(v) -> None:
    """ros2cli's --qos-* options (they override what the publishers offer)."""
    v.add_argument("--qos-profile", choices=QOS_CHOICES["profile"])
    v.add_argument("--qos-depth", type=int)
    for policy in ("history", "reliability", "durability"):
        v.add_argument(f"--qos-{policy}", choices=QOS_CHOICES[policy])


def _qos(cli, args, topic: str, depth: int = 10):
    """The publishers' QoS (as ros2cli adapts it), or the preset, with --qos-* overrides."""
    from rclpy.qos import (
        DurabilityPolicy,
        HistoryPolicy,
        QoSPresetProfiles,
        QoSProfile,
        ReliabilityPolicy,
    )
    if args.qos_profile:
        qos = QoSPresetProfiles.get_from_short_key(args.qos_profile)
        qos = QoSProfile(history=qos.history, depth=qos.depth, reliability=qos.reliability,
                         durability=qos.durability)
    else:
        qos = qos_for_topic(cli.node, topic, depth=depth)
    if args.qos_depth is not None:
        qos.depth = args.qos_depth
    if args.qos_history:
        qos.history = HistoryPolicy.get_from_short_key(args.qos_history)
    if args.qos_reliability:
        qos.reliability = ReliabilityPolicy.get_from_short_key(args.qos_reliability)
    if args.qos_durability:
        qos.durability = DurabilityPolicy.get_from_short_key(args.qos_durability)
    return qos


def main(args) -> int:
    with CliNode(args=args) as cli:
        # (list, type, find: the daemon's answer, list -v's counts too)
        cli.discover(own=args.verb not in ("list", "type", "find"))
        return {"list": _list, "echo": _echo, "hz": _hz, "bw": _bw, "delay": _delay,
                "find": _find, "info": _info, "pub": _pub, "type": _type}[args.verb](cli, args)


def _topics(cli, args) -> list:
    return [(name, types) for name, types in sorted(cli.topic_names_and_types())
            if args.include_hidden_topics or not hidden(name)]


def _list(cli, args) -> int:
    topics = _topics(cli, args)
    if args.count_topics:
        print(len(topics))
    elif args.verbose:  # as ros2topic: the publishers' side, then the subscribers'
        for side in ("publisher", "subscriber"):
            count = cli.endpoint_counter(side + "s")
            lines = [f"{'Published' if side == 'publisher' else 'Subscribed'} topics:"]
            for name, types in topics:
                n = count(name)
                if n:
                    lines.append(f" * {name} [{', '.join(types)}] {n} {side}"
                                 f"{'s' if n > 1 else ''}")
            print("\n".join(lines) + "\n")
    else:
        for name, types in topics:
            print(f"{name} [{', '.join(types)}]" if args.show_types else name)
    return 0


def _find(cli, args) -> int:
    """The topics of exactly that type (as ros2topic's find)."""
    found = [name for name, types in _topics(cli, args) if args.topic_type in types]
    if args.count_topics:
        print(len(found))
    for name in [] if args.count_topics else found:
        print(name)
    return 0


def _type(cli, args) -> int:
    """As ros2topic: each type of the topic on a line; none: nothing printed, exit 1."""
    types = dict(cli.topic_names_and_types()).get(args.topic_name, [])  # (as given)
    for t in types:
        print(t)
    return 0 if types else 1


def _resolve(cli, args):
    topic = absolute_name(args.topic_name)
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
    """As ros2topic's echo: a message as YAML (--flow-style: collections of scalars in
    flow style), --csv, a --field that is not a message printed as Python prints it,
    --raw bytes, --filter on m, -i with the message info, lost messages reported."""
    from rclpy.event_handler import SubscriptionEventCallbacks
    topic, cls = _resolve(cli, args)
    if args.field:
        _field(cls(), args.field)  # fail early on a bad field
    test = _compile_filter(args.filter_expr)
    done = {"n": 0}
    fmt = {"truncate_length": None if args.full_length else args.truncate_length,
           "no_arr": args.no_arr, "no_str": args.no_str}

    def on_msg(msg, info):
        value = msg if args.raw else (_field(msg, args.field) if args.field else msg)
        if test is not None and not test(value):
            return
        done["n"] += 1
        meta = _message_info(info) if args.include_message_info else None
        if not hasattr(value, "get_fields_and_field_types"):  # raw bytes, a plain field
            if meta is not None:
                print(f"---Got new message, message info:---\n{meta}\n---Message data:---")
            print(value, end="\n---\n", flush=True)
        elif args.csv:
            line = to_csv(value, **fmt)
            if meta is not None:
                line = ",".join(str(x) for x in meta.values()) + "," + line
            print(line, flush=True)
        else:
            if meta is not None:
                print(yaml.dump(meta), end="---\n")
            print(to_yaml(value, flow_style=args.flow_style, **fmt), end="---\n", flush=True)

    def lost(status):
        print(f"A message was lost!!!\n\ttotal count change:{status.total_count_change}"
              f"\n\ttotal count: {status.total_count}", flush=True)
    events = SubscriptionEventCallbacks(message_lost=None if args.no_lost_messages else lost)
    cli.node.create_subscription(cls, topic, on_msg, _qos(cli, args, topic), raw=args.raw,
                                 event_callbacks=events)
    end = time.monotonic() + (args.timeout if args.timeout else math.inf)
    while time.monotonic() < end and not (args.once and done["n"]):
        cli.executor.spin_once(timeout_sec=0.05)
    return 0 if (done["n"] or not args.once) else 1


def _message_info(info) -> dict:
    """rclpy's message info as ros2topic prints it."""
    return {k: info[k] for k in ("source_timestamp", "received_timestamp",
                                 "publication_sequence_number", "reception_sequence_number")
            if k in info}


def _compile_filter(expr: str | None):
    """--filter's expression of m, or None; a broken one is one line."""
    if not expr:
        return None
    try:
        code = compile(expr, "--filter", "eval")
    except SyntaxError as exc:
        raise CliError(f"--filter {expr!r} is not a Python expression: {exc.msg}") from None

    def test(m) -> bool:
        try:
            return bool(eval(code, {"__builtins__": __builtins__}, {"m": m}))  # noqa: S307
        except Exception as exc:  # noqa: BLE001 - the user's expression (ros2cli: traceback)
            raise CliError(f"--filter {expr!r} failed on a message: "
                           f"{type(exc).__name__}: {exc}") from None
    return test


def _mean_std(values: list) -> tuple[float, float]:
    mean = sum(values) / len(values)
    return mean, math.sqrt(sum((v - mean) ** 2 for v in values) / len(values))


def _deadline(args) -> float:
    """When --duration (counted from the command's start) ends: never without it."""
    return time.monotonic() + (args.duration if args.duration else math.inf)


def _hz(cli, args) -> int:
    """As ros2topic's hz: the rate over the last `window` arrivals, every second; on the
    node's clock (sim time with -s) unless --wall-time."""
    end = _deadline(args)
    topic, cls = _resolve(cli, args)
    test = _compile_filter(args.filter_expr)
    stamps: list[float] = []
    clock = cli.node.get_clock()
    sim = getattr(args, "use_sim_time", False) and not args.wall_time

    def on_msg(m) -> None:
        if test is None or test(m):
            now = clock.now().nanoseconds * 1e-9 if sim else time.monotonic()
            if sim and stamps and now < stamps[-1]:  # (sim time went back: a reset)
                stamps.clear()
            if not sim or now > 0:  # (sim time before the first /clock: not counted)
                stamps.append(now)
            del stamps[:-args.window]
    cli.node.create_subscription(cls, topic, on_msg, qos_for_topic(cli.node, topic, depth=100))

    def report() -> None:  # (stamps: the last `window` arrivals, trimmed as they come)
        if len(stamps) < 2:
            print("no new messages")
            return
        gaps = [b - a for a, b in zip(stamps, stamps[1:], strict=False)]
        mean, std = _mean_std(gaps)
        if mean <= 0:  # (sim time standing still)
            print("no new messages")
            return
        print(f"average rate: {1.0 / mean:.3f}\n\tmin: {min(gaps):.3f}s max: "
              f"{max(gaps):.3f}s std dev: {std:.5f}s window: {len(stamps)}", flush=True)
    return _report_each_second(cli, end, report)


def _wait_for_type(cli, args, end: float):
    """The topic and its message class, waiting until it is published (as ros2topic's bw
    and delay wait) or `end`: then the class is None."""
    topic = absolute_name(args.topic_name)
    tname = None
    while tname is None:
        tname = topic_type(cli, topic, timeout=max(0.0, min(2.0, end - time.monotonic())))
        if tname is None and time.monotonic() >= end:
            return topic, None
    return topic, get_interface(tname)


def _report_each_second(cli, end: float, report) -> int:
    next_report = time.monotonic() + 1.0
    while time.monotonic() < end:
        cli.executor.spin_once(timeout_sec=0.01)
        if time.monotonic() >= next_report:
            next_report += 1.0
            report()
    return 0


def _bw(cli, args) -> int:
    """As ros2topic's bw: the serialized sizes of the last `window` messages, and bytes per
    second from the first of them to now, every second (B, KB or MB by the rate)."""
    from rclpy.qos import qos_profile_sensor_data
    end = _deadline(args)
    topic, cls = _wait_for_type(cli, args, end)
    if cls is None:  # (--duration passed before anyone published it)
        return 0
    seen: list[tuple[float, int]] = []

    def on_msg(data: bytes) -> None:
        seen.append((time.monotonic(), len(data)))
        del seen[:-args.window]
    cli.node.create_subscription(cls, topic, on_msg, qos_profile_sensor_data, raw=True)
    print(f"Subscribed to [{topic}]", flush=True)

    def report() -> None:
        if len(seen) < 2:
            return
        sizes = [n for _, n in seen]
        rate = sum(sizes) / (time.monotonic() - seen[0][0])
        unit, scale = ("B", 1) if rate < 1e3 else ("KB", 1e3) if rate < 1e6 else ("MB", 1e6)
        digits = 0 if unit == "B" else 2

        def text(x):
            return f"{x / scale:.{digits}f} {unit}"
        print(f"{text(rate)}/s from {len(sizes)} messages\n\tMessage size mean: "
              f"{text(sum(sizes) / len(sizes))} min: {text(min(sizes))} max: "
              f"{text(max(sizes))}", flush=True)
    return _report_each_second(cli, end, report)


def _delay(cli, args) -> int:
    """As ros2topic's delay: the node's clock (sim time with -s) minus each message's
    header stamp over the last `window` messages, every second."""
    end = _deadline(args)
    topic, cls = _wait_for_type(cli, args, end)
    if cls is None:
        return 0
    if "header" not in cls.get_fields_and_field_types():
        raise CliError(f"the messages of '{topic}' ({cls.__name__}) have no header")
    delays: list[int] = []
    state = {"new": False}
    clock = cli.node.get_clock()

    def on_msg(msg) -> None:
        now = clock.now().nanoseconds
        if now == 0:  # (sim time before the first /clock)
            delays.clear()
            return
        delays.append(now - msg.header.stamp.sec * 10**9 - msg.header.stamp.nanosec)
        del delays[:-args.window]
        state["new"] = True
    cli.node.create_subscription(cls, topic, on_msg, qos_for_topic(cli.node, topic))

    def report() -> None:
        if not delays:
            return
        if not state["new"]:
            print("no new messages", flush=True)
            return
        state["new"] = False
        mean, std = _mean_std(delays)
        print(f"average delay: {mean * 1e-9:.3f}\n\tmin: {min(delays) * 1e-9:.3f}s max: "
              f"{max(delays) * 1e-9:.3f}s std dev: {std * 1e-9:.5f}s window: "
              f"{len(delays)}", flush=True)
    return _report_each_second(cli, end, report)


def _info(cli, args) -> int:
    topic = absolute_name(args.topic_name)
    types = dict(cli.topic_names_and_types()).get(topic)
    if not types:
        raise CliError(f"Unknown topic '{topic}'")
    end = "\n\n" if args.verbose else "\n"  # as ros2topic's info verb prints
    print(f"Type: {types[0] if len(types) == 1 else types}", end=end)
    print(f"Publisher count: {cli.node.count_publishers(topic)}", end=end)
    if args.verbose:
        for info in cli.node.get_publishers_info_by_topic(topic):
            print(info, end=end)
    print(f"Subscription count: {cli.node.count_subscribers(topic)}", end=end)
    if args.verbose:
        for info in cli.node.get_subscriptions_info_by_topic(topic):
            print(info, end=end)
    return 0


def _pub(cli, args) -> int:
    topic = absolute_name(args.topic_name)
    cls = get_interface(args.message_type)
    msg = cls()
    text = sys.stdin.buffer.read(1 << 24).decode(errors="replace") if args.stdin \
        else args.values
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CliError("the passed value needs to be a dictionary in YAML format: "
                       f"{' '.join(str(exc).split())}") from None
    def now():
        return cli.node.get_clock().now().to_msg()
    fill(msg, values, now)  # checks the values before anything is published
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
    if args.qos_profile or args.qos_reliability or args.qos_durability or args.qos_depth \
            or args.qos_history:
        qos = _qos(cli, args, topic)
    pub = cli.node.create_publisher(cls, topic, qos)
    times = 1 if args.once else args.times
    wait = args.wait_matching_subscriptions
    if wait is None:
        wait = 1 if times else 0
    limit = args.max_wait_time_secs
    if wait == 0 and limit is not None:
        raise CliError("--max-wait-time-secs option is only effective with "
                       "--wait-matching-subscriptions, --once or --times")
    waited = 0.0  # (as ros2topic: the line once a second, a look every 0.1 s)
    while pub.get_subscription_count() < wait:
        if waited % 1.0 < 0.05:
            print(f"Waiting for at least {wait} matching subscription(s)...", flush=True)
        if limit is not None and waited >= limit:
            raise CliError(f"Timed out waiting for subscribers: Expected {wait} subcribers "
                           f"but only got {pub.get_subscription_count()} subscribers")
        cli.spin_for(0.1)
        waited = round(waited + 0.1, 6)
    print("publisher: beginning loop")
    count = 0
    while True:
        count += 1
        if count > 1:
            fill(msg, values, now)  # 'auto' and 'now' stamped at every publish, as ros2cli
        pub.publish(msg)
        if args.print_nth and count % args.print_nth == 0:
            print(f"publishing #{count}: {msg}\n", flush=True)
        if times and count >= times:
            # let reliable delivery finish before leaving
            cli.spin_for(max(args.keep_alive, 0.3))
            return 0
        cli.spin_for(1.0 / args.rate)
