"""ros2 bag record -o DIR (TOPICS... | -a), ros2 bag info DIR, ros2 bag play DIR

Writes rosbag2's MCAP storage (DIR/DIR_0.mcap, the default) or its sqlite3 storage
(`-s sqlite3`: DIR/DIR_0.db3) with the CDR bytes as received (raw subscriptions, no
re-serialisation), `ros2msg` schemas with their dependencies, and DIR/metadata.yaml, so
Foxglove, rosbags and real rosbag2 read it; plays and reads both (bag_storage.py).
"""

from __future__ import annotations

import argparse
import re
import sqlite3
import sys
import threading
import time
from pathlib import Path

import yaml
from rclpy.qos import QoSProfile

from gso_msgs_py import drain
from gso_msgs_py.spec import NS_PER_S
from gso_msgs_py.stops import StopFlag, on_stop

from .bag_storage import (
    SUFFIX,
    WRITERS,
    SplitWriter,
    bag_metadata,
    read_file,
    schema_text,
    storage_files,
)
from .common import (
    CliError,
    CliNode,
    absolute_name,
    get_interface,
    hidden,
    matching_qos,
    qos_for_topic,
)

__all__ = ["SplitWriter", "bag_metadata", "schema_text"]  # (tests use them from here)


def add_parser(sub):
    p = sub.add_parser("bag", help="Various rosbag related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("record")
    v.add_argument("topics_positional", nargs="*", metavar="topics")
    v.add_argument("--topics", nargs="+", default=[], metavar="Topic")
    v.add_argument("-a", "--all", action="store_true")
    v.add_argument("--all-topics", action="store_true")
    v.add_argument("-e", "--regex", default="")
    v.add_argument("-x", "--exclude-regex", default="")
    v.add_argument("--exclude-topics", nargs="+", default=[], metavar="Topic")
    v.add_argument("--include-unpublished-topics", action="store_true")
    v.add_argument("--include-hidden-topics", action="store_true")
    v.add_argument("--all-services", action="store_true",
                   help="also record every service's events (service introspection)")
    v.add_argument("--use-sim-time", action="store_true",
                   help="Stamp messages with simulation time from /clock; nothing is "
                        "written before the first /clock message")
    v.add_argument("-d", "--max-bag-duration", type=int, default=0,
                   help="split the bag into files of at most this many seconds (0: one file)")
    v.add_argument("-b", "--max-bag-size", type=int, default=0,
                   help="split the bag into files of at most this many bytes of messages "
                   "(0: no limit)")
    v.add_argument("--topic-types", nargs="+", default=[], metavar="TopicType",
                   help="also record every topic of these types")
    v.add_argument("--qos-profile-overrides-path", default=None, metavar="FILE",
                   help="a YAML file: topic -> QoS the recorder subscribes with (as play's)")
    v.add_argument("--exclude-topic-types", nargs="+", default=[], metavar="ExcludeTopicTypes",
                   help="topic types not recorded (on top of --all, --topics, --regex)")
    v.add_argument("--no-discovery", action="store_true",
                   help="only topics present at startup (its first second) are recorded")
    v.add_argument("-p", "--polling-interval", type=int, default=100,
                   help="ms between two looks for new topics (no effect with --no-discovery)")
    v.add_argument("--ignore-leaf-topics", action="store_true",
                   help="Ignore topics without a subscription.")
    v.add_argument("--custom-data", nargs="*", default=[], metavar="KEY=VALUE",
                   help="key=value pairs stored in metadata.yaml under custom_data (the last "
                   "value of a key wins)")
    v.add_argument("--start-paused", action="store_true",
                   help="start paused: nothing is written until /<node-name>/resume (a "
                   "std_srvs/srv/Trigger here)")
    # (accepted for rosbag2's command lines; no effect here: no keyboard controls, the
    # messages go to the file every second, one log level)
    v.add_argument("--disable-keyboard-controls", action="store_true")
    v.add_argument("--max-cache-size", type=int, default=100 * 1024 * 1024)
    v.add_argument("--log-level", default="info",
                   choices=["debug", "info", "warn", "error", "fatal"])
    v.add_argument("--node-name", default="rosbag2_recorder")
    v.add_argument("-o", "--output")
    v.add_argument("-s", "--storage", default="mcap", choices=sorted(SUFFIX))
    v = verbs.add_parser("info")
    v.add_argument("bag_path")
    v.add_argument("-s", "--storage", default="", choices=["", *sorted(SUFFIX)])
    v.add_argument("-t", "--topic-name", action="store_true", help="Only display topic names.")
    v.add_argument("-v", "--verbose", action="store_true",
                   help="Display request/response information for services")
    v = verbs.add_parser("list", help="Print information about available plugins to the "
                         "screen")
    v.add_argument("plugin_type", choices=["storage", "converter", "compressor",
                                           "decompressor"], help="lists available plugins")
    v.add_argument("-v", "--verbose", action="store_true",
                   help="output verbose information about the available plugin")
    v = verbs.add_parser("reindex", help="Reconstruct metadata.yaml from the bag's files")
    v.add_argument("bag_path")
    v.add_argument("-s", "--storage", default="mcap", choices=sorted(SUFFIX))
    v = verbs.add_parser("play")
    v.add_argument("bag_path")
    v.add_argument("-s", "--storage", default="mcap", choices=sorted(SUFFIX))
    v.add_argument("-r", "--rate", type=_positive, default=1.0)
    v.add_argument("--topics", nargs="+", default=[], metavar="topic")
    v.add_argument("-e", "--regex", default="")
    v.add_argument("-x", "--exclude-regex", default="")
    v.add_argument("--exclude-topics", nargs="+", default=[], metavar="topic")
    v.add_argument("-l", "--loop", action="store_true")
    v.add_argument("--remap", "-m", nargs="+", default=[])
    clocks = v.add_mutually_exclusive_group()
    clocks.add_argument("--clock", type=_positive, nargs="?", const=40.0, default=0.0)
    clocks.add_argument("--clock-topics", nargs="+", default=[], metavar="topic",
                        help="a /clock update (the message's log time) as each message on "
                        "these topics is played")
    clocks.add_argument("--clock-topics-all", action="store_true",
                        help="a /clock update before each message played")
    v.add_argument("--read-ahead-queue-size", type=int, default=1000,
                   help="accepted for rosbag2's command lines (this player reads as it plays)")
    v.add_argument("--qos-profile-overrides-path", default=None, metavar="FILE",
                   help="a YAML file: topic -> QoS (history, depth, reliability, durability, "
                   "deadline, lifespan, liveliness, liveliness_lease_duration)")
    v.add_argument("-d", "--delay", type=float, default=0.0)
    v.add_argument("--start-offset", type=_non_negative_s, default=0.0,
                   help="Start the playback player this many seconds into the bag file.")
    v.add_argument("--playback-duration", type=float, default=-1.0,
                   help="Playback duration, in seconds. Negative durations mark an "
                   "infinite playback. Default is -1.0.")
    until = v.add_mutually_exclusive_group()
    until.add_argument("--playback-until-sec", type=float, default=-1.0,
                       help="Playback until timestamp, expressed in seconds since epoch. "
                       "Negative: no limit (the default)")
    until.add_argument("--playback-until-nsec", type=int, default=-1,
                       help="Playback until timestamp, expressed in nanoseconds since "
                       "epoch. Negative: no limit (the default)")
    v.add_argument("-p", "--start-paused", action="store_true")
    v.add_argument("--publish-service-requests", action="store_true",
                   help="also play the recorded service events (/<service>/_service_event)")
    v.add_argument("--disable-keyboard-controls", action="store_true")
    v.add_argument("-w", "--wait-for-all-acked", type=_non_negative_ms, default=None,
                   metavar="TIMEOUT", help="wait until every reliable subscriber acknowledged "
                   "every message, at most TIMEOUT ms (0: no limit), before ending")
    p.set_defaults(func=main)


def _non_negative_ms(text: str) -> int:
    value = int(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"timeout must be >= 0 ms, got {value}")
    return value


def _non_negative_s(text: str) -> float:
    value = float(text)
    if not value >= 0:  # (nan too)
        raise argparse.ArgumentTypeError(f"must be a number of seconds >= 0, got {text}")
    return value


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise ValueError(f"{text} is not positive")
    return value


# rosbag2's offered QoS in metadata (Jazzy: version 9), as rosbag2_storage's qos.cpp writes it
INFINITE = {"sec": 9223372036, "nsec": 854775807}  # RMW_DURATION_INFINITE
POLICY_NAMES = {  # rmw_qos_*_policy_to_str; discovery does not carry history and depth
    "history": {0: "system_default", 1: "keep_last", 2: "keep_all"},
    "reliability": {0: "system_default", 1: "reliable", 2: "best_effort", 4: "best_available"},
    "durability": {0: "system_default", 1: "transient_local", 2: "volatile",
                   4: "best_available"},
    "liveliness": {0: "system_default", 1: "automatic", 3: "manual_by_topic",
                   5: "best_available"},
}


def _rmw_time(duration) -> dict:
    ns = duration.nanoseconds
    if ns >= INFINITE["sec"] * 10**9 + INFINITE["nsec"]:
        return dict(INFINITE)
    return {"sec": ns // 10**9, "nsec": ns % 10**9}


def qos_entry(qos) -> dict:
    """One offered QoS profile in metadata version 9's layout."""
    def name(policy, value):
        return POLICY_NAMES[policy].get(int(value), "unknown")
    return {"history": name("history", qos.history), "depth": int(qos.depth),
            "reliability": name("reliability", qos.reliability),
            "durability": name("durability", qos.durability),
            "deadline": _rmw_time(qos.deadline), "lifespan": _rmw_time(qos.lifespan),
            "liveliness": name("liveliness", qos.liveliness),
            "liveliness_lease_duration": _rmw_time(qos.liveliness_lease_duration),
            "avoid_ros_namespace_conventions": bool(qos.avoid_ros_namespace_conventions)}


def main(args) -> int:
    if args.verb == "play":
        return play(args)
    if args.verb == "reindex":
        return reindex(Path(args.bag_path))
    if args.verb == "list":
        return list_plugins(args.plugin_type, args.verbose)
    return record(args) if args.verb == "record" else info(args.bag_path, args.topic_name,
                                                           args.verbose)


# What this recorder and player have, as rosbag2's plugins describe themselves (their
# plugin_description.xml in rosbag2 jazzy): the two storages; no converter, no compression.
PLUGINS = {"storage": [
    ("mcap", "rosbag2 storage plugin using the MCAP file format",
     "rosbag2_storage_plugins::MCAPStorage",
     "rosbag2_storage::storage_interfaces::ReadWriteInterface"),
    ("sqlite3", "Plugin to write to SQLite3 databases", "rosbag2_storage_plugins::SqliteStorage",
     "rosbag2_storage::storage_interfaces::ReadWriteInterface")]}


QOS_DURATIONS = ("deadline", "lifespan", "liveliness_lease_duration")
QOS_VALUES = ("depth", "avoid_ros_namespace_conventions")
QOS_POLICIES = ("history", "reliability", "durability", "liveliness")


def qos_overrides(path: str | None) -> dict:
    """rosbag2's --qos-profile-overrides-path: a YAML mapping of topic -> QoS fields (the
    policies by their short names, depth, durations as {sec, nsec}); one line for a file
    that is not one."""
    if path is None:
        return {}
    from rclpy import qos as q
    from rclpy.duration import Duration

    from gso_msgs_py.params_yaml import load_params_text
    try:
        with open(path, encoding="utf-8") as f:
            doc = load_params_text(f.read())  # (no anchors, bounded depth)
    except (OSError, UnicodeDecodeError, ValueError) as exc:
        raise CliError(f"--qos-profile-overrides-path {path}: "
                       f"{getattr(exc, 'strerror', None) or exc}") from None
    if not isinstance(doc, dict):
        raise CliError(f"--qos-profile-overrides-path {path}: not a mapping of topic -> QoS")
    policy = {"history": q.HistoryPolicy, "reliability": q.ReliabilityPolicy,
              "durability": q.DurabilityPolicy, "liveliness": q.LivelinessPolicy}
    out = {}
    for topic, fields in doc.items():
        if not isinstance(fields, dict):
            raise CliError(f"{path}: the QoS of {topic!r} is not a mapping")
        given = {}
        for key, value in fields.items():
            try:
                if key in QOS_DURATIONS:
                    if not isinstance(value, dict) or set(value) != {"sec", "nsec"}:
                        raise ValueError("a duration is {sec: S, nsec: N}")
                    d = Duration(seconds=value["sec"], nanoseconds=value["nsec"])
                    if d.nanoseconds < 0:
                        raise ValueError("a duration may not be negative")
                    given[key] = d
                elif key in QOS_POLICIES:
                    names = policy[key].short_keys()
                    if str(value) not in names:
                        raise ValueError(f"not one of {', '.join(names)}")
                    given[key] = policy[key].get_from_short_key(str(value))
                elif key in QOS_VALUES:
                    if isinstance(value, bool) != (key != "depth") or value < 0:
                        raise ValueError("must be a number >= 0" if key == "depth"
                                         else "must be true or false")
                    given[key] = value
                else:
                    raise ValueError("not a QoS field")
            except (KeyError, ValueError, TypeError) as exc:
                raise CliError(f"{path}: {topic}: {key}: {value!r}: {exc}") from None
        out[absolute_name(str(topic))] = q.QoSProfile(
            **{"depth": 10, **given})
    return out


def pause_services(node, paused: threading.Event, running: str, said=None) -> None:
    """The player's and the recorder's ~/pause and ~/resume: set or clear `paused`, answer
    'paused' or `running`, and said(paused) if given. (rosbag2's are rosbag2_interfaces/srv/*,
    which is not installable here: std_srvs/srv/Trigger.)"""
    from std_srvs.srv import Trigger

    def service(pause: bool):
        def call(_req, resp):
            if pause:
                paused.set()
            else:
                paused.clear()
            if said is not None:
                said(pause)
            resp.success, resp.message = True, "paused" if pause else running
            return resp
        return call
    node.create_service(Trigger, "~/pause", service(True))
    node.create_service(Trigger, "~/resume", service(False))


def list_plugins(kind: str, verbose: bool) -> int:
    """`ros2 bag list storage|converter|compressor|decompressor [-v]`, in ros2bag's form."""
    if verbose:
        print(f"available {kind} plugins are:")
    for name, description, type_name, base in PLUGINS.get(kind, []):
        print(f"name: {name}" if verbose else name)
        if verbose:
            print(f"\t{description}\n\ttype: {type_name}\n\tbase_class: {base}")
    return 0


def load_metadata(bag: Path) -> dict:
    """The bag's rosbag2_bagfile_information, or one line saying what is wrong with it."""
    path = bag / "metadata.yaml"
    if not path.is_file():
        hint = (f" (an interrupted recording? `ros2 bag reindex {bag}` rebuilds it)"
                if storage_files(bag) else "")
        raise CliError(f"Could not read metadata for {bag}: no metadata.yaml{hint}")
    try:
        meta = yaml.safe_load(path.read_text())["rosbag2_bagfile_information"]
        for key in ("relative_file_paths", "topics_with_message_count", "message_count"):
            meta[key]  # noqa: B018 - present, or the file is not rosbag2's
        for t in meta["topics_with_message_count"]:
            t["topic_metadata"]["name"], t["topic_metadata"]["type"]  # noqa: B018
    except (OSError, UnicodeDecodeError, yaml.YAMLError, KeyError, TypeError) as exc:
        what = f"missing {exc}" if isinstance(exc, KeyError) else type(exc).__name__
        raise CliError(f"{path} is not a rosbag2 metadata file ({what}); "
                       f"`ros2 bag reindex {bag}` rebuilds it from the bag's files") from None
    return meta


def reindex(bag: Path, quiet: bool = False) -> int:
    """rosbag2's `ros2 bag reindex`: metadata.yaml made again from the readable messages
    of the bag's storage files (<bag>_0.mcap or .db3, <bag>_1..., in order)."""
    if not bag.is_dir():
        raise CliError(f"Bag directory {bag} does not exist")
    paths = storage_files(bag)
    if not paths:
        raise CliError(f"No .mcap or .db3 files in {bag} to reindex")

    def warn(text):
        if not quiet:
            print(f"[WARN] [ros2bag]: {text}", file=sys.stderr, flush=True)
    meta = metadata_of(paths, warn)
    write_metadata(bag, meta)
    if not quiet:
        print(f"[INFO] [ros2bag]: Reindexed {bag}: {meta['message_count']} message(s) in "
              f"{len(paths)} file(s)", flush=True)
    return 0


def metadata_of(paths: list[Path], warn) -> dict:
    """A bag's metadata from its storage files alone (what they hold that is readable)."""
    files, channels = [], {}
    for path in paths:
        f = {"path": path.name, "start": None, "end": 0, "count": 0}
        for schema, channel, message in read_file(path, warn):
            meta = channel.metadata or {}
            try:
                qos = yaml.safe_load(meta.get("offered_qos_profiles", "")) or []
            except yaml.YAMLError:
                qos = []
            c = channels.setdefault(channel.topic, {
                "type": schema.name if schema else "", "qos": qos if isinstance(qos, list) else [],
                "hash": meta.get("topic_type_hash", ""), "count": 0})
            c["count"] += 1
            f["count"] += 1
            f["start"] = message.log_time if f["start"] is None else min(f["start"],
                                                                           message.log_time)
            f["end"] = max(f["end"], message.log_time)
        f["start"] = f["end"] if f["start"] is None else f["start"]
        files.append(f)
    return bag_metadata(files, channels, storage="sqlite3" if paths and paths[0].suffix ==
                        ".db3" else "mcap")


def open_bag(path: str, warn=lambda _text: None) -> tuple[Path, dict]:
    """(the folder the bag's files are in, its metadata): a bag folder, or a single .mcap
    or .db3 file as rosbag2 opens one (its metadata from the file itself)."""
    p = Path(path)
    if p.is_file() and p.suffix in (".mcap", ".db3"):
        return p.parent, metadata_of([p], warn)
    if not p.is_dir():
        raise CliError(f"No storage could be initialized from the inputs: {path}")
    return p, load_metadata(p)


PLAYER_DEPTH = 1000  # a reliable subscriber that matches late is repaired from this history


def recorded_qos(profiles: list) -> QoSProfile:
    """The QoS a player offers: the recorded publishers' (a latched topic replays
    latched: transient local if every recorded publisher was; reliable likewise; none
    recorded: reliable)."""
    return matching_qos([(q.get("reliability") == "reliable",
                          q.get("durability") == "transient_local") for q in profiles],
                        max([PLAYER_DEPTH] + [int(q.get("depth", 0)) for q in profiles]),
                        True)


def play(args) -> int:
    """The bag's messages with their recorded spacing (log time) / rate, in log-time order,
    the recorded bytes as they are, on topics offering the recorded QoS."""
    args.playback_until_ns = args.playback_until_nsec if args.playback_until_nsec >= 0 else (
        round(args.playback_until_sec * NS_PER_S) if args.playback_until_sec >= 0 else -1)
    import re

    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock

    from gso_msgs_py.dds import use_loopback_profile

    def warn(text):
        print(f"[WARN] [rosbag2_player]: {text}", file=sys.stderr, flush=True)
    bag, meta = open_bag(args.bag_path)  # (a damaged file warns once, when it is played)
    remap = {}
    for item in args.remap:
        old, sep, new = item.partition(":=")
        if not sep:
            raise CliError(f"remap must be old:=new, got {item!r}")
        remap[absolute_name(old)] = absolute_name(new)
    wanted = {absolute_name(t) for t in args.topics}
    excluded = {absolute_name(t) for t in args.exclude_topics}

    def plays(topic: str) -> bool:
        if topic in excluded or (args.exclude_regex and re.search(args.exclude_regex, topic)):
            return False
        if wanted or args.regex:
            return topic in wanted or bool(args.regex and re.search(args.regex, topic))
        return True
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"]
              for t in meta["topics_with_message_count"] if plays(t["topic_metadata"]["name"])
              and (args.publish_service_requests or not is_service_event(
                  t["topic_metadata"]["name"], t["topic_metadata"]["type"]))}

    use_loopback_profile()
    rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()  # (a signal handler takes no lock: see StopFlag)
    on_stop(stop)
    node = rclpy.create_node("rosbag2_player")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    paused = threading.Event()
    if args.start_paused:
        paused.set()
    pause_services(node, paused, "playing")
    overrides = qos_overrides(args.qos_profile_overrides_path)
    pubs = {}
    for name, md in topics.items():
        profiles = md.get("offered_qos_profiles") or []
        try:
            msg_type = get_interface(md["type"])
        except CliError as exc:  # a type not installed here: the rest plays
            warn(f"Topic {name} is not played: its type {md['type']} is not installed "
                 f"here ({exc})")
            continue
        pubs[name] = node.create_publisher(msg_type, remap.get(name, name), overrides.get(
            name) or recorded_qos(profiles if isinstance(profiles, list) else []))
    clock_pub = node.create_publisher(Clock, "/clock", 10) \
        if args.clock or args.clock_topics or args.clock_topics_all else None
    files = [bag / f for f in meta["relative_file_paths"]]
    for path in files:
        if not path.is_file():
            warn(f"{path.name}, listed in metadata.yaml, is missing: its messages are not "
                 f"played")
    try:
        from . import daemon
        graph = daemon.graph(args)  # (the settled graph: who listens to the bag's topics)
        _wait_for_subscribers(node, executor, pubs, stop,
                              graph.get("subscribers") if graph else None)
        while not stop.is_set():
            if args.delay > 0:
                stop.wait(args.delay)
            _play_once(files, pubs, clock_pub, args, stop, paused, executor, warn)
            if not args.loop:
                break
        if args.wait_for_all_acked is not None and not stop.is_set():
            from rclpy.duration import Duration
            limit = Duration(nanoseconds=args.wait_for_all_acked * 1_000_000 or 10**18)
            for pub in pubs.values():  # (a best-effort publisher answers at once)
                pub.wait_for_all_acked(limit)
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _wait_for_subscribers(node, executor, pubs: dict, stop, listeners: dict | None,
                          longest: float = 5.0, grace: float = 1.0) -> None:
    """Before the first message: until the player's publishers have matched the
    subscribers the daemon's settled graph shows on the played topics (`listeners`:
    topic -> count), and have for `grace` s (the subscriber's side matches later), at
    most `longest` s. So a subscriber started before the player gets the whole bag (with a
    fixed 0.3 s it got as few as 1 of 20), and a bag nobody listens to starts at once.
    Without a daemon (None): 1 s of discovery, then the same for what was found."""
    start, matched = time.monotonic(), None
    while not stop.is_set() and time.monotonic() - start < longest:
        executor.spin_once(timeout_sec=0.05)
        now = time.monotonic()
        if listeners is None and now - start < 1.0:
            continue
        want = {p: (listeners.get(p.topic_name, 0) if listeners is not None
                    else node.count_subscribers(p.topic_name)) for p in pubs.values()}
        if not any(want.values()):
            return
        if not all(p.get_subscription_count() >= n for p, n in want.items()):
            matched = None
        elif matched is None:
            matched = now
        elif now - matched >= grace:
            return


def _play_once(files, pubs, clock_pub, args, stop, paused, executor, warn) -> None:
    """One pass over the bag: message k at wall start + (t_k - t_0) / rate, t_0 the first
    message's log time plus --start-offset; messages after t_0 + --playback-duration
    (when >= 0) are not played."""
    from rosgraph_msgs.msg import Clock

    from gso_msgs_py.contract import time_from_ns
    t0 = wall0 = None
    next_clock = 0.0
    clock_topics = {absolute_name(t) for t in args.clock_topics}
    offset = round(args.start_offset * 1e9)
    for path in files:
        if not path.is_file():
            continue
        for _schema, channel, message in read_file(path, warn):
            pub = pubs.get(channel.topic)
            if pub is None:
                continue
            if t0 is None:
                t0, wall0 = message.log_time + offset, time.monotonic()
            if message.log_time < t0:
                continue
            if 0 <= args.playback_duration < (message.log_time - t0) / 1e9 or (
                    args.playback_until_ns >= 0 and message.log_time > args.playback_until_ns):
                return
            due = wall0 + (message.log_time - t0) / 1e9 / args.rate
            while not stop.is_set():
                now = time.monotonic()
                if paused.is_set():  # the bag clock stands still while paused
                    executor.spin_once(timeout_sec=0.05)
                    wall0 += time.monotonic() - now
                    due += time.monotonic() - now
                    continue
                if args.clock and now >= next_clock:
                    bag_ns = t0 + int((now - wall0) * args.rate * 1e9)
                    clock_pub.publish(Clock(clock=time_from_ns(bag_ns)))
                    next_clock = now + 1.0 / args.clock
                if now >= due:
                    break
                executor.spin_once(timeout_sec=min(due - now, 0.02))
            if stop.is_set():
                return
            if args.clock_topics_all or channel.topic in clock_topics:
                clock_pub.publish(Clock(clock=time_from_ns(message.log_time)))
            pub.publish(bytes(message.data))


def recordable(topic: str, args, publishers: int, type_name: str = "") -> bool:
    """rosbag2's topic filter (rosbag2_transport TopicFilter, Jazzy), in its order: -a, or
    a named topic, or -e; then --exclude-topics and -x; a hidden topic only with
    --include-hidden-topics (named or not; said once); one without publishers only with
    --include-unpublished-topics. Service events (/<service>/_service_event) only with
    --all-services."""
    if is_service_event(topic, type_name):
        return args.all_services
    named = {absolute_name(t) for t in args.topics + args.topics_positional}
    if not (args.all or args.all_topics) and topic not in named and not (
            args.regex and re.search(args.regex, topic)) and type_name not in args.topic_types:
        return False
    if topic in {absolute_name(t) for t in args.exclude_topics}:
        return False
    if args.exclude_regex and re.search(args.exclude_regex, topic):
        return False
    if type_name in args.exclude_topic_types:
        return False
    if hidden(topic) and not args.include_hidden_topics:
        if not _HIDDEN_SAID:
            _HIDDEN_SAID.append(topic)
            print("[WARN] [rosbag2_transport]: Hidden topics are not recorded. Enable them "
                  "with --include-hidden-topics", file=sys.stderr, flush=True)
        return False
    return publishers > 0 or args.include_unpublished_topics


_HIDDEN_SAID: list = []


def _check_topic_name(topic: str) -> None:
    """A topic name rcl would refuse ('/a//b', '/../x', 'a b') is one line, exit 1, as
    rosbag2 refuses it (it was accepted, and nothing was ever recorded)."""
    from rclpy.validate_full_topic_name import validate_full_topic_name
    full = absolute_name(topic)
    try:
        validate_full_topic_name(full)
    except Exception as exc:  # noqa: BLE001 - rclpy's InvalidTopicNameException
        reason = str(exc).splitlines()[0].split(": ", 1)[-1].rstrip(":")
        raise CliError(f"Invalid topic name '{topic}': {reason}") from None


def record(args) -> int:
    if not (args.all or args.all_topics or args.topics or args.topics_positional or args.regex
            or args.topic_types):
        raise CliError("Need to specify at least one option out of --all, --all-topics, "
                       "--topic-types, --regex, topics")
    if args.max_bag_size < 0 or args.max_bag_duration < 0:
        raise CliError("--max-bag-size and --max-bag-duration must be >= 0 (0: no split)")
    if args.polling_interval <= 0:
        raise CliError(f"--polling-interval must be > 0 ms, got {args.polling_interval}")
    overrides = qos_overrides(args.qos_profile_overrides_path)
    custom = {}
    for item in args.custom_data:
        key, sep, value = item.partition("=")
        if not sep or not key:
            raise CliError(f"--custom-data takes key=value pairs, got {item!r}")
        custom[key] = value
    for topic in args.topics + args.topics_positional:
        _check_topic_name(topic)
    out = Path(args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    try:
        if out.exists():
            raise CliError(f"Output folder '{out}' already exists.")
        out.mkdir(parents=True)
    except OSError as exc:
        raise CliError(f"Cannot create the output folder '{out}': "
                       f"{exc.strerror or exc}") from None
    bag = WRITERS[args.storage](out, args.max_bag_duration * NS_PER_S, args.max_bag_size)
    stop = StopFlag()  # (a signal handler takes no lock: see StopFlag)
    by_sub: dict = {}
    cli = CliNode("bag_fallback")  # (the recorder's own subscriber node)
    if args.use_sim_time:  # log time = the node's clock, i.e. /clock
        from rclpy.parameter import Parameter
        cli.node.set_parameters([Parameter("use_sim_time", Parameter.Type.BOOL, True)])
    clock = cli.node.get_clock()
    tag = f"[INFO] [{args.node_name}]:"
    paused = threading.Event()
    if args.start_paused:
        paused.set()
        print(f"{tag} Recording is paused: /{args.node_name}/resume starts it", flush=True)
    # (on a node of their own, whose executor never takes the recorded messages)
    import rclpy
    from rclpy.executors import SingleThreadedExecutor
    services = rclpy.create_node(args.node_name, start_parameter_services=False,
                                 context=cli.node.context)
    pause_services(services, paused, "recording", lambda pause: print(
        f"{tag} {'Pausing' if pause else 'Resuming'} recording.", flush=True))
    control = SingleThreadedExecutor(context=cli.node.context)
    control.add_node(services)

    def metadata(meta: dict) -> dict:
        if custom:
            meta["custom_data"] = dict(custom)
        return meta
    # Ctrl-C, SIGTERM, SIGHUP end the recording; the file is finished below in any case
    on_stop(stop)
    try:
        def subscribe_new():
            for topic, types in cli.node.get_topic_names_and_types():
                if topic in bag.channels or not types:
                    continue
                publishers = cli.node.get_publishers_info_by_topic(topic)
                if not recordable(topic, args, len(publishers), types[0]):
                    continue
                if args.ignore_leaf_topics and not cli.node.count_subscribers(topic):
                    continue
                tname = types[0]
                type_hash = next((str(i.topic_type_hash) for i in publishers
                                  if i.topic_type == tname), "")
                bag.add_topic(topic, tname, [qos_entry(i.qos_profile) for i in publishers],
                              type_hash)
                sub = cli.node.create_subscription(
                    get_interface(tname), topic, lambda _m: None,
                    overrides.get(topic) or qos_for_topic(cli.node, topic, depth=1000),
                    raw=True)
                by_sub[sub] = topic
                print(f"{tag} Subscribed to topic '{topic}'", flush=True)

        def write(sub, data):
            now = clock.now().nanoseconds if args.use_sim_time else time.time_ns()
            if now == 0 or paused.is_set():  # sim time before the first /clock: not written
                return
            bag.write(by_sub[sub], bytes(data), now)
        next_scan, started = 0.0, time.monotonic()
        write_metadata(out, metadata(bag.metadata()))  # a bag from the start (no messages)
        while not stop.is_set():
            if time.monotonic() >= next_scan and not (
                    args.no_discovery and time.monotonic() - started > 1.0):
                known = len(bag.channels)
                subscribe_new()
                next_scan = time.monotonic() + args.polling_interval / 1000
                if len(bag.channels) != known:
                    write_metadata(out, metadata(bag.metadata()))
            if args.use_sim_time:
                cli.executor.spin_once(timeout_sec=0)  # the time source's /clock
            control.spin_once(timeout_sec=0)  # pause, resume
            # taken directly (gso_msgs_py.drain): an executor falls behind at ~1 kHz
            if not drain(by_sub, write):
                time.sleep(0.002)
            if bag.flush_due():  # what is on disk is a bag, counted, at every second
                write_metadata(out, metadata(bag.metadata()))
        meta = metadata(bag.finish())
    except (OSError, sqlite3.Error) as exc:  # disk full, file too large, the folder gone
        bag.abandon()
        why = getattr(exc, "strerror", None) or exc
        print(f"[ERROR] [{args.node_name}]: Writing '{out}' failed: {why}. "
              f"Recording stopped; what was written up to the last second is kept "
              f"(`ros2 bag reindex {out}` counts it).", file=sys.stderr, flush=True)
        try:
            reindex(out, quiet=True)
        except (OSError, CliError):
            pass
        return 1
    finally:
        control.shutdown()
        services.destroy_node()
        cli.close()
    write_metadata(out, meta)
    print(f"{tag} Recording stopped: {out}", flush=True)
    return 0


def write_metadata(out: Path, meta: dict) -> None:
    """metadata.yaml replaced whole (a reader never sees half of one)."""
    from gso_msgs_py.files import atomic_file
    with atomic_file(out / "metadata.yaml", "w") as f:
        yaml.safe_dump({"rosbag2_bagfile_information": meta}, f, sort_keys=False)


def _size(n: int) -> str:
    """rosbag2's file size: B without decimals, else one decimal in KiB ... TiB."""
    units, size, i = ("B", "KiB", "MiB", "GiB", "TiB"), float(n), 0
    while size >= 1024 and i < 4:
        size, i = size / 1024, i + 1
    return f"{size:.0f} {units[i]}" if i == 0 else f"{size:.1f} {units[i]}"


def _seconds(ns: int) -> str:
    return f"{ns // NS_PER_S}.{ns % NS_PER_S:09d}"


def _time_point(ns: int) -> str:
    t = time.localtime(ns // NS_PER_S)
    date = time.strftime("%b ", t) + f"{t.tm_mday:2d}" + time.strftime(" %Y", t)
    return f"{date} {time.strftime('%H:%M:%S', t)}.{ns % NS_PER_S:09d} ({_seconds(ns)})"


def is_service_event(name: str, type_name: str) -> bool:
    return name.endswith("/_service_event") and type_name.endswith("_Event")


def info(path: str, names_only: bool = False, verbose: bool = False) -> int:
    """What rosbag2's `ros2 bag info` prints (rosbag2_py format_bag_metadata, Jazzy); -t:
    the topic names only; -v: each service's request and response counts, read from its
    recorded events."""
    folder, m = open_bag(path)
    if names_only and verbose:
        print("Warning! You have set both the '-t' and '-v' parameters. The '-t' parameter "
              "will be ignored.")
    elif names_only:
        for t in m["topics_with_message_count"]:
            md = t["topic_metadata"]
            if not is_service_event(md["name"], md["type"]):
                print(md["name"])
        return 0
    # (rosbag2 counts the bag's folder, metadata.yaml included; a single file: the file)
    size = Path(path).stat().st_size if Path(path).is_file() else \
        sum(f.stat().st_size for f in folder.iterdir() if f.is_file())
    start = int(m["starting_time"]["nanoseconds_since_epoch"])
    duration = int(m["duration"]["nanoseconds"])
    pad = " " * 19
    topics, services = [], []
    for t in m["topics_with_message_count"]:
        md = t["topic_metadata"]
        (services if is_service_event(md["name"], md["type"]) else topics).append(t)
    lines = ["", "Files:             " + f"\n{pad}".join(m["relative_file_paths"]),
             f"Bag size:          {_size(size)}",
             f"Storage id:        {m['storage_identifier']}",
             f"ROS Distro:        {m.get('ros_distro') or 'unknown'}",
             f"Duration:          {_seconds(duration)}s",
             f"Start:             {_time_point(start)}",
             f"End:               {_time_point(start + duration)}",
             f"Messages:          {m['message_count'] - sum(t['message_count'] for t in services)}"]
    for i, t in enumerate(topics):
        md = t["topic_metadata"]
        head = "Topic information: " if i == 0 else pad
        lines.append(f"{head}Topic: {md['name']} | Type: {md['type']} | Count: "
                     f"{t['message_count']} | Serialization Format: {md['serialization_format']}")
    if not topics:
        lines.append("Topic information: ")
    lines.append(f"Service:           {len(services)}")
    if not services:
        lines.append("Service information: ")
    counts = _service_counts(folder, m, services) if verbose else {}
    for i, t in enumerate(services):
        md = t["topic_metadata"]
        head = "Service information: " if i == 0 else " " * 21
        name = md["name"][: -len("/_service_event")]
        count = (f"Request Count: {counts[md['name']][0]} | Response Count: "
                 f"{counts[md['name']][1]}" if verbose else
                 f"Event Count: {t['message_count']}")
        lines.append(f"{head}Service: {name} | Type: {md['type'][:-len('_Event')]} | {count} | "
                     f"Serialization Format: {md['serialization_format']}")
    print("\n".join(lines) + ("\n" if verbose else ""))
    return 0


def _service_counts(folder: Path, meta: dict, services: list) -> dict:
    """topic -> (requests, responses): the distinct (client, sequence number) of each
    kind among a service's recorded events (service_msgs/ServiceEventInfo), as rosbag2."""
    from rclpy.serialization import deserialize_message
    wanted = {}
    for t in services:
        md = t["topic_metadata"]
        try:
            wanted[md["name"]] = get_interface(md["type"][:-len("_Event")], "srv").Event
        except CliError:
            pass
    seen = {name: (set(), set()) for name in (t["topic_metadata"]["name"] for t in services)}
    for path in (folder / f for f in meta["relative_file_paths"]):
        if not path.is_file():
            continue
        for _schema, channel, message in read_file(path, lambda _text: None):
            event = wanted.get(channel.topic)
            if event is None:
                continue
            info = deserialize_message(bytes(message.data), event).info
            key = (bytes(info.client_gid), info.sequence_number)
            seen[channel.topic][0 if info.event_type in (0, 1) else 1].add(key)
    return {name: (len(req), len(resp)) for name, (req, resp) in seen.items()}
