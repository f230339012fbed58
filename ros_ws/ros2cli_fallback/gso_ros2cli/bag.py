"""ros2 bag record -o DIR (TOPICS... | -a), ros2 bag info DIR, ros2 bag play DIR

Writes rosbag2's MCAP storage: DIR/DIR_0.mcap with the CDR bytes as received
(raw subscriptions, no re-serialisation), `ros2msg` schemas with their
dependencies, and DIR/metadata.yaml, so Foxglove and real rosbag2 read it.
"""

from __future__ import annotations

import os
import signal
import threading
import time
from pathlib import Path

import yaml
from ament_index_python.packages import get_package_share_directory
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from gso_msgs_py import drain

from .common import CliError, CliNode, get_interface, qos_for_topic

SEPARATOR = "=" * 80


def add_parser(sub):
    p = sub.add_parser("bag", help="Various rosbag related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("record")
    v.add_argument("topics", nargs="*")
    v.add_argument("-a", "--all", action="store_true")
    v.add_argument("-o", "--output")
    v.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    v = verbs.add_parser("info")
    v.add_argument("bag_path")
    v = verbs.add_parser("play")
    v.add_argument("bag_path")
    v.add_argument("-s", "--storage", default="mcap", choices=["mcap"])
    v.add_argument("-r", "--rate", type=_positive, default=1.0)
    v.add_argument("--topics", nargs="+", default=[], metavar="topic")
    v.add_argument("-e", "--regex", default="")
    v.add_argument("-x", "--exclude-regex", default="")
    v.add_argument("--exclude-topics", nargs="+", default=[], metavar="topic")
    v.add_argument("-l", "--loop", action="store_true")
    v.add_argument("--remap", "-m", nargs="+", default=[])
    v.add_argument("--clock", type=_positive, nargs="?", const=40.0, default=0.0)
    v.add_argument("-d", "--delay", type=float, default=0.0)
    v.add_argument("-p", "--start-paused", action="store_true")
    v.add_argument("--disable-keyboard-controls", action="store_true")
    p.set_defaults(func=main)


def _positive(text: str) -> float:
    value = float(text)
    if not value > 0:
        raise ValueError(f"{text} is not positive")
    return value


def _msg_text(type_name: str) -> str:
    pkg, kind, name = type_name.split("/")
    path = Path(get_package_share_directory(pkg)) / kind / f"{name}.{kind}"
    return path.read_text()


def schema_text(type_name: str) -> str:
    """The .msg text with every dependency appended, as rosbag2 stores it."""
    parts = [_msg_text(type_name).rstrip("\n")]
    seen = {type_name}
    todo = [get_interface(type_name)]
    while todo:
        cls = todo.pop()
        for ftype in cls.get_fields_and_field_types().values():
            inner = ftype.split("<", 1)[-1].rstrip(">").split("[")[0].split(",")[0]
            if "/" not in inner:
                continue
            pkg, name = inner.split("/")
            full = f"{pkg}/msg/{name}"
            if full in seen:
                continue
            seen.add(full)
            parts.append(f"{SEPARATOR}\nMSG: {pkg}/{name}\n" + _msg_text(full).rstrip("\n"))
            todo.append(get_interface(full))
    return "\n".join(parts) + "\n"


# rosbag2's metadata (Jazzy: version 9), as rosbag2_storage's yaml.hpp / qos.cpp write it
METADATA_VERSION = 9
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


def bag_metadata(file_name: str, channels: dict, start: int, end: int) -> dict:
    """rosbag2_storage::BagMetadata as rosbag2 encodes it (version 9)."""
    total = sum(c["count"] for c in channels.values())
    duration = max(0, end - start)
    return {
        "version": METADATA_VERSION, "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t, "type": c["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": c["qos"],
                                "type_description_hash": c["hash"]},
             "message_count": c["count"]} for t, c in sorted(channels.items())],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": None, "ros_distro": "jazzy"}


def main(args) -> int:
    if args.verb == "play":
        return play(args)
    return record(args) if args.verb == "record" else info(args.bag_path)


def recorded_qos(profiles: list) -> QoSProfile:
    """The QoS a player offers: the recorded publishers' (a latched topic replays
    latched: transient local if every recorded publisher was; reliable likewise)."""
    def every(key, value):
        return bool(profiles) and all(q.get(key) == value for q in profiles)
    return QoSProfile(
        depth=max([10] + [int(q.get("depth", 0)) for q in profiles]),
        reliability=ReliabilityPolicy.RELIABLE if every("reliability", "reliable")
        else ReliabilityPolicy.BEST_EFFORT if profiles else ReliabilityPolicy.RELIABLE,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if every("durability", "transient_local")
        else DurabilityPolicy.VOLATILE)


def play(args) -> int:
    """The bag's messages with their recorded spacing (log time) / rate, in log-time order,
    the recorded bytes as they are, on topics offering the recorded QoS."""
    import re

    import rclpy
    from mcap.reader import make_reader
    from rclpy.executors import SingleThreadedExecutor
    from rclpy.signals import SignalHandlerOptions
    from rosgraph_msgs.msg import Clock
    from std_srvs.srv import Trigger

    from gso_msgs_py.dds import use_loopback_profile
    meta_path = Path(args.bag_path) / "metadata.yaml"
    if not meta_path.is_file():
        raise CliError(f"No storage could be initialized from the inputs: {args.bag_path}")
    meta = yaml.safe_load(meta_path.read_text())["rosbag2_bagfile_information"]
    remap = {}
    for item in args.remap:
        old, sep, new = item.partition(":=")
        if not sep:
            raise CliError(f"remap must be old:=new, got {item!r}")
        remap[old if old.startswith("/") else "/" + old] = new if new.startswith("/") \
            else "/" + new
    wanted = {t if t.startswith("/") else "/" + t for t in args.topics}
    excluded = {t if t.startswith("/") else "/" + t for t in args.exclude_topics}

    def plays(topic: str) -> bool:
        if topic in excluded or (args.exclude_regex and re.search(args.exclude_regex, topic)):
            return False
        if wanted or args.regex:
            return topic in wanted or bool(args.regex and re.search(args.regex, topic))
        return True
    topics = {t["topic_metadata"]["name"]: t["topic_metadata"]
              for t in meta["topics_with_message_count"] if plays(t["topic_metadata"]["name"])}
    use_loopback_profile()
    rclpy.init(args=None, signal_handler_options=SignalHandlerOptions.NO)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    node = rclpy.create_node("rosbag2_player")
    executor = SingleThreadedExecutor()
    executor.add_node(node)
    paused = threading.Event()
    if args.start_paused:
        paused.set()

    def service(action):
        def call(_req, resp):
            action()
            resp.success, resp.message = True, "paused" if paused.is_set() else "playing"
            return resp
        return call
    # (rosbag2's player offers rosbag2_interfaces/srv/*, which is not installable here:
    # the fallback's pause and resume are std_srvs/srv/Trigger)
    node.create_service(Trigger, "~/pause", service(paused.set))
    node.create_service(Trigger, "~/resume", service(paused.clear))
    pubs = {}
    for name, md in topics.items():
        profiles = md.get("offered_qos_profiles") or []
        pubs[name] = node.create_publisher(get_interface(md["type"]), remap.get(name, name),
                                           recorded_qos(profiles if isinstance(profiles, list)
                                                        else []))
    clock_pub = node.create_publisher(Clock, "/clock", 10) if args.clock else None
    files = [Path(args.bag_path) / f for f in meta["relative_file_paths"]]
    try:
        executor.spin_once(timeout_sec=0.3)  # let subscribers match before the first message
        while not stop.is_set():
            if args.delay > 0:
                stop.wait(args.delay)
            _play_once(files, pubs, clock_pub, args, stop, paused, executor, make_reader)
            if not args.loop:
                break
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def _play_once(files, pubs, clock_pub, args, stop, paused, executor, make_reader) -> None:
    """One pass over the bag: message k at wall start + (t_k - t_0) / rate."""
    from rosgraph_msgs.msg import Clock

    from gso_msgs_py.contract import time_from_ns
    t0 = wall0 = None
    next_clock = 0.0
    for path in files:
        with open(path, "rb") as f:
            for _schema, channel, message in make_reader(f).iter_messages(log_time_order=True):
                pub = pubs.get(channel.topic)
                if pub is None:
                    continue
                if t0 is None:
                    t0, wall0 = message.log_time, time.monotonic()
                due = wall0 + (message.log_time - t0) / 1e9 / args.rate
                while not stop.is_set():
                    now = time.monotonic()
                    if paused.is_set():  # the bag clock stands still while paused
                        executor.spin_once(timeout_sec=0.05)
                        wall0 += time.monotonic() - now
                        due += time.monotonic() - now
                        continue
                    if clock_pub is not None and now >= next_clock:
                        bag_ns = t0 + int((now - wall0) * args.rate * 1e9)
                        clock_pub.publish(Clock(clock=time_from_ns(bag_ns)))
                        next_clock = now + 1.0 / args.clock
                    if now >= due:
                        break
                    executor.spin_once(timeout_sec=min(due - now, 0.02))
                if stop.is_set():
                    return
                pub.publish(bytes(message.data))


def record(args) -> int:
    from mcap.writer import Writer
    if not args.all and not args.topics:
        raise CliError("Need to specify at least one option out of --all, topics")
    out = Path(args.output or time.strftime("rosbag2_%Y_%m_%d-%H_%M_%S"))
    if out.exists():
        raise CliError(f"Output folder '{out}' already exists.")
    out.mkdir(parents=True)
    file_name = f"{out.name}_0.mcap"
    stream = open(out / file_name, "wb")  # noqa: SIM115 - closed below
    writer = Writer(stream)
    writer.start(profile="ros2", library="gso_ros2cli")
    stop = threading.Event()
    channels: dict[str, dict] = {}
    by_sub: dict = {}
    wanted = {t if t.startswith("/") else "/" + t for t in args.topics}
    first, last = [None], [None]
    cli = CliNode("bag")
    # Ctrl-C / SIGTERM end the recording; the file is finished below in any case
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    schemas: dict[str, int] = {}  # one schema per type, as rosbag2's MCAP plugin
    try:
        def subscribe_new():
            for topic, types in cli.node.get_topic_names_and_types():
                if topic in channels or not (args.all or topic in wanted) or not types:
                    continue
                if args.all and topic in ("/rosout", "/parameter_events"):
                    continue
                tname = types[0]
                if tname not in schemas:
                    schemas[tname] = writer.register_schema(
                        name=tname, encoding="ros2msg", data=schema_text(tname).encode())
                publishers = cli.node.get_publishers_info_by_topic(topic)
                qos = [qos_entry(i.qos_profile) for i in publishers]
                type_hash = next((str(i.topic_type_hash) for i in publishers
                                  if i.topic_type == tname), "")
                cid = writer.register_channel(
                    topic=topic, message_encoding="cdr", schema_id=schemas[tname],
                    metadata={"offered_qos_profiles": yaml.safe_dump(qos, sort_keys=False),
                              "topic_type_hash": type_hash})
                ch = {"id": cid, "type": tname, "count": 0, "qos": qos, "hash": type_hash}
                channels[topic] = ch

                sub = cli.node.create_subscription(
                    get_interface(tname), topic, lambda _m: None,
                    qos_for_topic(cli.node, topic, depth=1000), raw=True)
                by_sub[sub] = ch
                print(f"[INFO] [rosbag2_recorder]: Subscribed to topic '{topic}'", flush=True)
        def write(sub, data):
            ch = by_sub[sub]
            now = time.time_ns()
            first[0] = first[0] or now
            last[0] = now
            writer.add_message(channel_id=ch["id"], log_time=now, data=bytes(data),
                               publish_time=now, sequence=0)  # (rosbag2 writes 0)
            ch["count"] += 1
        next_scan = 0.0
        while not stop.is_set():
            if time.monotonic() >= next_scan:
                subscribe_new()
                next_scan = time.monotonic() + 0.5
            # taken directly (gso_msgs_py.drain): an executor falls behind at ~1 kHz
            if not drain(by_sub, write):
                time.sleep(0.002)
    finally:
        cli.close()
        meta = bag_metadata(file_name, channels, first[0] or 0, last[0] or 0)
        # the MCAP carries its own copy, as rosbag2's plugin writes it (a bag is readable
        # from the .mcap alone)
        writer.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            meta, sort_keys=False)})
        writer.finish()
        stream.close()
        with open(out / "metadata.yaml", "w") as f:
            yaml.safe_dump({"rosbag2_bagfile_information": meta}, f, sort_keys=False)
    print(f"[INFO] [rosbag2_recorder]: Recording stopped: {out}", flush=True)
    return 0


def info(path: str) -> int:
    meta_path = Path(path) / "metadata.yaml"
    if not meta_path.is_file():
        raise CliError(f"Could not read metadata for {path}")
    m = yaml.safe_load(meta_path.read_text())["rosbag2_bagfile_information"]
    size = sum(os.path.getsize(Path(path) / f) for f in m["relative_file_paths"])
    start = m["starting_time"]["nanoseconds_since_epoch"] / 1e9
    dur = m["duration"]["nanoseconds"] / 1e9
    fmt = "%b %d %Y %H:%M:%S"
    print(f"Files:             {', '.join(m['relative_file_paths'])}")
    print(f"Bag size:          {size / 1024:.1f} KiB")
    print(f"Storage id:        {m['storage_identifier']}")
    print(f"ROS Distro:        {m.get('ros_distro', '')}")
    print(f"Duration:          {dur:.9f}s")
    print(f"Start:             {time.strftime(fmt, time.localtime(start))} ({start:.9f})")
    print(f"End:               {time.strftime(fmt, time.localtime(start + dur))} "
          f"({start + dur:.9f})")
    print(f"Messages:          {m['message_count']}")
    topics = m["topics_with_message_count"]
    for i, t in enumerate(topics):
        head = "Topic information: " if i == 0 else " " * 19
        md = t["topic_metadata"]
        print(f"{head}Topic: {md['name']} | Type: {md['type']} | Count: {t['message_count']} | "
              f"Serialization Format: {md['serialization_format']}")
    return 0
