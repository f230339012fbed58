"""rosbag2's two storage plugins, as files: MCAP (`<bag>_N.mcap`, the default) and sqlite3
(`<bag>_N.db3`). Readers yield (schema, channel, message) with the attributes the player
and reindex use (schema.name; channel.topic, channel.metadata; message.log_time,
message.data) whatever the storage; writers split files at a duration and keep what
was written readable at every second (a killed recorder loses at most the last one).
"""
from __future__ import annotations

import sqlite3
import struct
import time
from collections.abc import Iterator
from pathlib import Path
from types import SimpleNamespace

import yaml
from ament_index_python.packages import get_package_share_directory

from .common import get_interface
from .errors import CliError

METADATA_VERSION = 9  # rosbag2's metadata (Jazzy), as rosbag2_storage's yaml.hpp writes it
SEPARATOR = "=" * 80
SUFFIX = {"mcap": ".mcap", "sqlite3": ".db3"}


IDL_NAMES = {"double": "float64", "float": "float32", "boolean": "bool", "octet": "byte"}


def _definition(cls) -> tuple[str, list]:
    """A message class's .msg text (its file when it has one) and the classes it uses. A
    generated type without a file (a service's _Request/_Response/_Event) is written from
    its fields, in .msg syntax."""
    from rosidl_parser import definition as d
    module = cls.__module__.split(".")
    pkg, kind = module[0], module[1]
    used, lines = [], []

    def name_of(t) -> str:
        if isinstance(t, d.NamespacedType):
            used.append(get_interface("/".join([*t.namespaces, t.name])))
            return f"{t.namespaces[0]}/{t.name}"
        if isinstance(t, d.BoundedString):
            return f"string<={t.maximum_size}"
        if isinstance(t, (d.UnboundedString, d.UnboundedWString)):
            return "string" if isinstance(t, d.UnboundedString) else "wstring"
        return IDL_NAMES.get(t.typename, t.typename)
    for field, t in zip(cls.get_fields_and_field_types(), cls.SLOT_TYPES, strict=True):
        if isinstance(t, d.Array):
            text = f"{name_of(t.value_type)}[{t.size}]"
        elif isinstance(t, d.BoundedSequence):
            text = f"{name_of(t.value_type)}[<={t.maximum_size}]"
        elif isinstance(t, d.UnboundedSequence):
            text = f"{name_of(t.value_type)}[]"
        else:
            text = name_of(t)
        lines.append(f"{text} {field}")
    path = None
    try:
        path = Path(get_package_share_directory(pkg)) / kind / f"{cls.__name__}.{kind}"
    except (LookupError, ValueError):
        pass
    if path is not None and path.is_file() and kind == "msg":
        return path.read_text(), used
    return "\n".join(lines) + "\n", used


def schema_text(type_name: str) -> str:
    """The .msg text with every dependency appended, as rosbag2 stores it."""
    text, deps = _definition(get_interface(type_name))
    parts = [text.rstrip("\n")]
    seen = {type_name}
    todo = [deps]  # (each definition read once: its text now, its dependencies later)
    while todo:
        for dep in todo.pop():
            module = dep.__module__.split(".")
            full = f"{module[0]}/{module[1]}/{dep.__name__}"
            if full in seen:
                continue
            seen.add(full)
            text, more = _definition(dep)
            parts.append(f"{SEPARATOR}\nMSG: {module[0]}/{dep.__name__}\n" +
                         text.rstrip("\n"))
            todo.append(more)
    return "\n".join(parts) + "\n"


def bag_metadata(files: list[dict], channels: dict, counts: dict | None = None,
                 storage: str = "mcap") -> dict:
    """rosbag2_storage::BagMetadata as rosbag2 encodes it (version 9), over `files`
    (path, start, end, count; start None: no message yet); counts: per-topic counts if
    not the channels' own."""
    counts = {t: c["count"] for t, c in channels.items()} if counts is None else counts
    files = [{**f, "start": f["end"] if f["start"] is None else f["start"]} for f in files]
    start = min((f["start"] for f in files), default=0)
    end = max((f["end"] for f in files), default=0)
    return {
        "version": METADATA_VERSION, "storage_identifier": storage,
        "duration": {"nanoseconds": max(0, end - start)},
        "starting_time": {"nanoseconds_since_epoch": start},
        "message_count": sum(f["count"] for f in files),
        "topics_with_message_count": [
            {"topic_metadata": {"name": t, "type": c["type"], "serialization_format": "cdr",
                                "offered_qos_profiles": c["qos"],
                                "type_description_hash": c["hash"]},
             "message_count": counts.get(t, 0)} for t, c in sorted(channels.items())
            if t in counts],
        "compression_format": "", "compression_mode": "",
        "relative_file_paths": [f["path"] for f in files],
        "files": [{"path": f["path"], "starting_time": {"nanoseconds_since_epoch": f["start"]},
                   "duration": {"nanoseconds": max(0, f["end"] - f["start"])},
                   "message_count": f["count"]} for f in files],
        "custom_data": None, "ros_distro": "jazzy"}


def storage_files(bag: Path) -> list[Path]:
    """The bag's storage files in rosbag2's order (<bag>_0, <bag>_1, ..., _10)."""
    paths = [p for suffix in SUFFIX.values() for p in bag.glob(f"*{suffix}")]
    return sorted(paths, key=lambda p: (len(p.stem), p.stem))


def read_file(path: Path, warn) -> Iterator:
    """(schema, channel, message) of every readable message of one storage file."""
    return read_db3(path, warn) if path.suffix == ".db3" else read_mcap(path, warn)


def read_mcap(path: Path, warn) -> Iterator:
    """Every readable message of one MCAP file: a complete file in log-time order through
    its index; a file without one (a recorder killed, a disk full) or cut short, in file
    order up to where it breaks, with one warning."""
    from mcap.exceptions import McapError
    from mcap.reader import make_reader
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader
    try:
        f = open(path, "rb")  # noqa: SIM115 - closed below
    except OSError as exc:
        warn(f"{path.name}: {exc.strerror or exc}; skipped")
        return
    with f:
        try:
            indexed = make_reader(f).get_summary() is not None
        except (McapError, EOFError, ValueError, struct.error):
            indexed = False  # no usable index: read it as a stream
        if indexed:
            f.seek(0)
            twice = _channel_defined_twice(f, StreamReader, Channel)
            if twice:
                warn(f"{path.name}: channel id {twice[0]} is defined twice ({twice[1]} and "
                     f"{twice[2]}): which topic its messages are on cannot be told; skipped")
                return
            f.seek(0)
            count = 0
            try:
                for item in make_reader(f).iter_messages(log_time_order=True):
                    count += 1
                    yield item
                return
            except Exception as exc:  # noqa: BLE001 - a damaged chunk in an indexed file
                warn(f"{path.name} is damaged ({type(exc).__name__}): {count} message(s) "
                     f"read from it")
                return
        f.seek(0)
        schemas, channels, count = {}, {}, 0
        try:
            for record in StreamReader(f, record_size_limit=1 << 30).records:
                if isinstance(record, Schema):
                    schemas[record.id] = record
                elif isinstance(record, Channel):
                    known = channels.get(record.id)
                    if known is not None and _differ(known, record):
                        warn(f"{path.name}: channel id {record.id} is defined twice "
                             f"({known.topic} and {record.topic}): which topic its "
                             f"messages are on cannot be told; {count} message(s) read "
                             "before it, the rest skipped")
                        return
                    channels[record.id] = record
                elif isinstance(record, Message) and record.channel_id in channels:
                    count += 1
                    channel = channels[record.channel_id]
                    yield schemas.get(channel.schema_id), channel, record
            return  # complete after all
        except Exception as exc:  # noqa: BLE001 - any broken tail (cut, bad chunk)
            if path.stat().st_size == 0:
                warn(f"{path.name} is empty: nothing to read from it")
                return
            reason = type(exc).__name__
        warn(f"{path.name} is not finished (an interrupted recording? it ends with "
             f"{reason}): {count} message(s) read from it")


def _differ(a, b) -> bool:
    return (a.topic, a.schema_id, a.message_encoding) != (b.topic, b.schema_id,
                                                          b.message_encoding)


def _channel_defined_twice(f, StreamReader, Channel) -> tuple | None:
    """(id, first topic, second topic) of a channel id that two different channel records
    use, anywhere in the file (an index reader keeps the last one, and the messages of the
    first would be read as the second's); None when each id has one meaning."""
    seen = {}
    try:
        for record in StreamReader(f, record_size_limit=1 << 30).records:
            if isinstance(record, Channel):
                known = seen.setdefault(record.id, record)
                if _differ(known, record):
                    return record.id, known.topic, record.topic
    except Exception:  # noqa: BLE001 - a damaged part: the indexed read says so
        pass
    return None


def read_db3(path: Path, warn) -> Iterator:
    """Every readable message of one rosbag2 sqlite3 file (tables topics and messages, as
    rosbag2_storage_default_plugins and rosbags write them), in timestamp order; a file
    that is not one, or damaged, is one warning with what was read."""
    if not path.is_file() or path.stat().st_size == 0:
        warn(f"{path.name} is {'empty' if path.is_file() else 'missing'}: nothing to read "
             "from it")
        return
    count = 0
    try:
        # (as a URI, read only: the path percent-encoded, or '#', '?', '%' in it cut it
        # short); a file another connection holds locked is waited for, LOCK_WAIT s at most
        db = sqlite3.connect(f"{path.absolute().as_uri()}?mode=ro", uri=True,
                             timeout=LOCK_WAIT)
    except sqlite3.Error as exc:
        warn(f"{path.name}: {exc}; skipped")
        return
    try:
        topics = {}
        columns = {row[1] for row in db.execute("PRAGMA table_info(topics)")}
        hashed = "type_description_hash" in columns
        for row in db.execute("SELECT id, name, type, offered_qos_profiles" +
                              (", type_description_hash" if hashed else "") + " FROM topics"):
            topics[row[0]] = (SimpleNamespace(name=row[2]), SimpleNamespace(
                topic=row[1], metadata={"offered_qos_profiles": row[3] or "",
                                        "topic_type_hash": row[4] if hashed else ""}))
        for topic_id, stamp, data in db.execute(
                "SELECT topic_id, timestamp, data FROM messages ORDER BY timestamp, id"):
            if topic_id in topics:
                count += 1
                schema, channel = topics[topic_id]
                yield schema, channel, SimpleNamespace(log_time=stamp, data=data)
    except sqlite3.OperationalError as exc:
        if "locked" not in str(exc) and "busy" not in str(exc):
            warn(f"{path.name} is damaged or not a rosbag2 sqlite3 file ({exc}): {count} "
                 "message(s) read from it")
        else:  # not damage: another program holds it; nothing is decided from a part
            raise BagLocked(f"{path} is locked by another program (waited {LOCK_WAIT:g} s; "
                            f"{count} message(s) read): try again when it lets go") from None
    except sqlite3.DatabaseError as exc:
        warn(f"{path.name} is damaged or not a rosbag2 sqlite3 file ({exc}): {count} "
             "message(s) read from it")
    finally:
        db.close()


LOCK_WAIT = 5.0  # s a reader waits for a .db3 that another connection has locked


class BagLocked(CliError):
    """A storage file another program holds locked: one line, exit 1, nothing written."""


class SplitWriter:
    """Storage files of at most `max_ns` each, or `max_bytes` of messages each (0: no
    limit; the message that goes over a limit starts the next file), as rosbag2 names them
    (<bag>_0.mcap, <bag>_1.mcap, ...): each file holds every topic known when it is
    opened or added later (a topic without messages has its channel and schema, as
    rosbag2 creates them with the topic) and its own rosbag2 metadata record."""

    FLUSH_S = 1.0  # what is written is flushed this often: a kill loses at most that
    storage = "mcap"

    def __init__(self, out: Path, max_ns: int, max_bytes: int = 0):
        self.out, self.max_ns, self.max_bytes = out, max_ns, max_bytes
        self.files: list[dict] = []  # path, start (None: no message yet), end, count
        self.channels: dict[str, dict] = {}  # topic -> type, qos, hash, count
        self.file = None  # the storage file open now
        self._flushed = time.monotonic()

    # the storage's part: open/close a file, add a topic, a message, flush
    def _open_file(self, path: Path) -> None:
        from mcap.writer import Writer
        self.stream = open(path, "wb")  # noqa: SIM115 - closed in _close_file
        self.file = Writer(self.stream, chunk_size=256 * 1024)
        self.file.start(profile="ros2", library="gso_ros2cli")
        self.schema_ids: dict[str, int] = {}  # one schema per type, as rosbag2's plugin
        self.channel_ids: dict[str, int] = {}

    def _add_topic(self, topic: str) -> None:
        c = self.channels[topic]
        if c["type"] not in self.schema_ids:
            self.schema_ids[c["type"]] = self.file.register_schema(
                name=c["type"], encoding="ros2msg", data=schema_text(c["type"]).encode())
        self.channel_ids[topic] = self.file.register_channel(
            topic=topic, message_encoding="cdr", schema_id=self.schema_ids[c["type"]],
            metadata={"offered_qos_profiles": yaml.safe_dump(c["qos"], sort_keys=False),
                      "topic_type_hash": c["hash"]})

    def _add_message(self, topic: str, data: bytes, log_time: int) -> None:
        self.file.add_message(channel_id=self.channel_ids[topic], log_time=log_time,
                              data=data, publish_time=log_time, sequence=0)  # (rosbag2: 0)

    def _flush_file(self) -> None:
        self.file.flush()

    def _close_file(self, meta: dict) -> None:
        self.file.add_metadata("rosbag2", {"serialized_metadata": yaml.safe_dump(
            meta, sort_keys=False)})
        self.file.finish()
        self.stream.close()

    def _drop_file(self) -> None:
        self.stream.close()

    # the same for every storage
    def _open(self) -> None:
        name = f"{self.out.name}_{len(self.files)}{SUFFIX[self.storage]}"
        self._open_file(self.out / name)
        self._file_counts: dict[str, int] = {}  # topic -> messages in this file
        self._file_bytes = 0  # of the messages written into it
        self.files.append({"path": name, "start": None, "end": 0, "count": 0})
        for topic in self.channels:
            self._add_topic(topic)
            self._file_counts[topic] = 0

    def _close(self) -> None:
        if self.file is None:
            return
        self._close_file(bag_metadata([self.files[-1]], self.channels,
                                      counts=self._file_counts, storage=self.storage))
        self.file = None

    def add_topic(self, topic: str, type_name: str, qos: list, type_hash: str) -> None:
        self.channels[topic] = {"type": type_name, "qos": qos, "hash": type_hash, "count": 0}
        if self.file is None:
            self._open()
        else:
            self._add_topic(topic)
            self._file_counts[topic] = 0

    def write(self, topic: str, data: bytes, log_time: int) -> None:
        f = self.files[-1] if self.files else None
        if self.file is None or (f["start"] is not None and (
                (self.max_ns and log_time - f["start"] >= self.max_ns)
                or (self.max_bytes and self._file_bytes + len(data) > self.max_bytes))):
            self._close()
            self._open()
            f = self.files[-1]
        self._add_message(topic, data, log_time)
        self._file_bytes += len(data)
        f["start"] = log_time if f["start"] is None else f["start"]
        f["end"], f["count"] = log_time, f["count"] + 1
        self.channels[topic]["count"] += 1
        self._file_counts[topic] += 1

    def flush_due(self) -> bool:
        """Flush what was written if FLUSH_S has passed (True: metadata worth rewriting)."""
        if self.file is None or time.monotonic() - self._flushed < self.FLUSH_S:
            return False
        self._flush_file()
        self._flushed = time.monotonic()
        return True

    def metadata(self) -> dict:
        return bag_metadata(self.files, self.channels, storage=self.storage)

    def finish(self) -> dict:
        if self.file is None:  # nothing recorded: still a readable, empty bag
            self._open()
        self._close()
        return self.metadata()

    def abandon(self) -> None:
        """After a write error: close the file as it is (what was flushed stays readable;
        `ros2 bag reindex` counts it)."""
        if self.file is not None:
            try:
                self._drop_file()
            except (OSError, sqlite3.Error):
                pass
            self.file = None


class Db3Writer(SplitWriter):
    """The sqlite3 storage: rosbag2's schema (version 4: schema, metadata, topics,
    message_definitions, messages), committed at every flush (WAL journal: a killed
    recorder leaves a readable file)."""

    storage = "sqlite3"

    def _open_file(self, path: Path) -> None:
        self.file = db = sqlite3.connect(path)
        db.execute("PRAGMA journal_mode=WAL")
        db.execute("PRAGMA synchronous=NORMAL")
        db.executescript("""
            CREATE TABLE schema(schema_version INTEGER PRIMARY KEY, ros_distro TEXT NOT NULL);
            CREATE TABLE metadata(id INTEGER PRIMARY KEY, metadata_version INTEGER NOT NULL,
                                  metadata TEXT NOT NULL);
            CREATE TABLE topics(id INTEGER PRIMARY KEY, name TEXT NOT NULL, type TEXT NOT NULL,
                                serialization_format TEXT NOT NULL,
                                offered_qos_profiles TEXT NOT NULL,
                                type_description_hash TEXT NOT NULL);
            CREATE TABLE message_definitions(id INTEGER PRIMARY KEY, topic_type TEXT NOT NULL,
                                             encoding TEXT NOT NULL,
                                             encoded_message_definition TEXT NOT NULL,
                                             type_description_hash TEXT NOT NULL);
            CREATE TABLE messages(id INTEGER PRIMARY KEY, topic_id INTEGER NOT NULL,
                                  timestamp INTEGER NOT NULL, data BLOB NOT NULL);
            CREATE INDEX timestamp_idx ON messages (timestamp ASC);
            INSERT INTO schema VALUES (4, 'jazzy');""")
        db.commit()
        self.topic_ids: dict[str, int] = {}
        self.defined: set[str] = set()

    def _add_topic(self, topic: str) -> None:
        c = self.channels[topic]
        cur = self.file.execute(
            "INSERT INTO topics (name, type, serialization_format, offered_qos_profiles, "
            "type_description_hash) VALUES (?, ?, 'cdr', ?, ?)",
            (topic, c["type"], yaml.safe_dump(c["qos"], sort_keys=False), c["hash"]))
        self.topic_ids[topic] = cur.lastrowid
        if c["type"] not in self.defined:
            self.defined.add(c["type"])
            self.file.execute(
                "INSERT INTO message_definitions (topic_type, encoding, "
                "encoded_message_definition, type_description_hash) VALUES (?, 'ros2msg', ?, ?)",
                (c["type"], schema_text(c["type"]), c["hash"]))
        self.file.commit()

    def _add_message(self, topic: str, data: bytes, log_time: int) -> None:
        self.file.execute("INSERT INTO messages (topic_id, timestamp, data) VALUES (?, ?, ?)",
                          (self.topic_ids[topic], log_time, data))

    def _flush_file(self) -> None:
        self.file.commit()

    def _close_file(self, meta: dict) -> None:
        self.file.execute("INSERT INTO metadata (metadata_version, metadata) VALUES (?, ?)",
                          (METADATA_VERSION, yaml.safe_dump(meta, sort_keys=False)))
        self.file.commit()
        self.file.execute("PRAGMA journal_mode=DELETE")  # one file again, as rosbag2 leaves it
        self.file.close()

    def _drop_file(self) -> None:
        self.file.close()


WRITERS = {"mcap": SplitWriter, "sqlite3": Db3Writer}
