"""ros2 bag record -o DIR (TOPICS... | -a), ros2 bag info DIR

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
    p.set_defaults(func=main)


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


def main(args) -> int:
    return record(args) if args.verb == "record" else info(args.bag_path)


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
    try:
        def subscribe_new():
            for topic, types in cli.node.get_topic_names_and_types():
                if topic in channels or not (args.all or topic in wanted) or not types:
                    continue
                if args.all and topic in ("/rosout", "/parameter_events"):
                    continue
                tname = types[0]
                schema = writer.register_schema(name=tname, encoding="ros2msg",
                                                data=schema_text(tname).encode())
                cid = writer.register_channel(topic=topic, message_encoding="cdr",
                                              schema_id=schema)
                ch = {"id": cid, "type": tname, "count": 0}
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
                               publish_time=now, sequence=ch["count"])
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
        writer.finish()
        stream.close()
        write_metadata(out, file_name, channels, first[0] or 0, last[0] or 0)
    print(f"[INFO] [rosbag2_recorder]: Recording stopped: {out}", flush=True)
    return 0


def write_metadata(out: Path, file_name: str, channels: dict, start: int, end: int) -> None:
    total = sum(c["count"] for c in channels.values())
    duration = max(0, end - start)
    doc = {"rosbag2_bagfile_information": {
        "version": 9, "storage_identifier": "mcap",
        "duration": {"nanoseconds": duration},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": total,
        "topics_with_message_count": [
            {"topic_metadata": {"name": t, "type": c["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": "", "type_description_hash": ""},
             "message_count": c["count"]} for t, c in sorted(channels.items())],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [file_name],
        "files": [{"path": file_name, "starting_time": {"nanoseconds_since_epoch": start},
                   "duration": {"nanoseconds": duration}, "message_count": total}],
        "custom_data": None, "ros_distro": "jazzy"}}
    with open(out / "metadata.yaml", "w") as f:
        yaml.safe_dump(doc, f, sort_keys=False)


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
