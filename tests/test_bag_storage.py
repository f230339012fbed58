"""rosbag2's sqlite3 storage beside MCAP, checked with an independent implementation
(rosbags, which reads and writes both as rosbag2 does): a sqlite3 bag rosbags wrote plays
and shows with our `ros2 bag`, one we record with `-s sqlite3` reads back with rosbags,
message for message; a topic without messages has its channel and schema in the MCAP file
(rosbag2 creates them with the topic)."""
from __future__ import annotations

import os
import signal
import subprocess

import pytest
import yaml
from rosproc import ros_env
from sensor_msgs.msg import JointState
from std_msgs.msg import String
from test_cli import record_joint_states, ros2

import gso_msgs_py as contract

rosbags = pytest.importorskip("rosbags")  # (requirements.txt: the tests' oracle)


def typestore():
    from rosbags.typesys import Stores, get_typestore
    return get_typestore(Stores.ROS2_JAZZY)


def test_a_sqlite3_bag_written_by_rosbags_shows_and_plays(ros, tmp_path):
    """(rosbag2's other storage, the default on many installs: info worked, play ended in
    a traceback, InvalidMagic.)"""
    from rosbags.rosbag2 import StoragePlugin, Writer
    ts = typestore()
    text = ts.types["std_msgs/msg/String"]
    bag = tmp_path / "sq"
    sent = [f"message {k}" for k in range(20)]
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as w:
        conn = w.add_connection("/probe_text", text.__msgtype__, typestore=ts)
        for k, data in enumerate(sent):
            w.write(conn, 10**18 + k * 20_000_000,
                    ts.serialize_cdr(text(data=data), text.__msgtype__))
    info = ros2(ros, "bag", "info", str(bag))
    assert info.returncode == 0 and "Storage id:        sqlite3" in info.stdout, info
    assert "Topic: /probe_text | Type: std_msgs/msg/String | Count: 20" in info.stdout
    got = []
    ros.probe.node.create_subscription(String, "/probe_text", lambda m: got.append(m.data),
                                       contract.RELIABLE)
    ros.probe.spin_for(0.5)
    play = subprocess.Popen(["ros2", "bag", "play", str(bag), "-s", "sqlite3", "-w", "5000"],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    assert ros.probe.spin_until(lambda: len(got) == 20 or play.poll() is not None, 60)
    ros.probe.spin_until(lambda: len(got) == 20, 5)
    out, err = play.communicate(timeout=30)
    assert play.returncode == 0 and "Traceback" not in err, err
    assert got == sent
    # the single file alone, as rosbag2 opens it
    one = ros2(ros, "bag", "info", str(next(bag.glob("*.db3"))))
    assert one.returncode == 0 and "Count: 20" in one.stdout, one


def record(ros, bag, *flags) -> subprocess.Popen:
    return subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), *flags],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def test_record_sqlite3_reads_back_with_rosbags_message_for_message(ros, tmp_path):
    from rosbags.rosbag2 import Reader
    bag = tmp_path / "rec"
    sent = [[k * 0.25, -k, 1e-9 * k] for k in range(40)]
    done = record_joint_states(ros, bag, sent, "-s", "sqlite3")
    assert done.returncode == 0, done.stdout
    assert [p.name for p in bag.iterdir()] and (bag / "rec_0.db3").is_file()
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "sqlite3" and meta["message_count"] == 40
    ts = typestore()
    with Reader(bag) as reader:  # rosbags: its own sqlite3 reader and CDR decoder
        assert reader.message_count == 40
        (conn,) = [c for c in reader.connections if c.topic == "/probe_data"]
        assert conn.msgtype == "sensor_msgs/msg/JointState"
        got = [list(ts.deserialize_cdr(raw, conn.msgtype).position)
               for _c, _t, raw in reader.messages(connections=[conn])]
    assert got == sent
    info = ros2(ros, "bag", "info", str(bag))
    assert "Storage id:        sqlite3" in info.stdout and "Count: 40" in info.stdout, info


def test_a_topic_without_messages_has_its_channel_in_the_mcap_file(ros, tmp_path):
    """(rosbag2 creates the channel and schema when the topic is created; ours had them
    only with a first message, so a silent topic was missing from the file.)"""
    from mcap.reader import make_reader
    bag = tmp_path / "quiet"
    pub = ros.probe.node.create_publisher(JointState, "/probe_quiet", contract.RELIABLE)
    rec = record(ros, bag, "/probe_quiet")
    assert ros.probe.spin_until(lambda: pub.get_subscription_count() > 0, 30)
    ros.probe.spin_for(1.0)
    os.killpg(rec.pid, signal.SIGINT)
    out, _ = rec.communicate(timeout=30)
    assert rec.returncode == 0, out
    with open(bag / "quiet_0.mcap", "rb") as f:
        summary = make_reader(f).get_summary()
    assert [c.topic for c in summary.channels.values()] == ["/probe_quiet"]
    assert [s.name for s in summary.schemas.values()] == ["sensor_msgs/msg/JointState"]
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 0
    assert [t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]] == \
        ["/probe_quiet"]


def rosbags_sqlite3_bag(bag, n: int = 20) -> None:
    from rosbags.rosbag2 import StoragePlugin, Writer
    ts = typestore()
    text = ts.types["std_msgs/msg/String"]
    with Writer(bag, version=9, storage_plugin=StoragePlugin.SQLITE3) as w:
        conn = w.add_connection("/probe_text", text.__msgtype__, typestore=ts)
        for k in range(n):
            w.write(conn, 10**18 + k * 20_000_000,
                    ts.serialize_cdr(text(data=f"m{k}"), text.__msgtype__))


@pytest.mark.light
def test_a_sqlite3_bag_whose_path_holds_uri_characters_reads_whole(tmp_path):
    """'#', '?' and '%' in the path: the file was opened as a URI with the path unquoted,
    so it read nothing ("no such table: topics") and created an empty file at the cut."""
    bag = tmp_path / "x" / "a#b?c%41d"
    bag.parent.mkdir()
    rosbags_sqlite3_bag(tmp_path / "plain")  # (rosbags' own writer fails at such a path)
    (tmp_path / "plain").rename(bag)
    res = subprocess.run(["ros2", "bag", "reindex", str(bag)], env=ros_env(1),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0 and "20 message(s)" in res.stdout, res
    assert "WARN" not in res.stderr, res.stderr
    assert sorted(p.name for p in tmp_path.joinpath("x").iterdir()) == ["a#b?c%41d"]


@pytest.mark.light
def test_a_locked_sqlite3_bag_is_said_locked_and_its_metadata_kept(tmp_path):
    """A .db3 another connection holds (BEGIN EXCLUSIVE) is not damaged: reindex waits
    5 s, then says it is locked, exit 1, metadata.yaml untouched (it wrote
    message_count 0 for a bag of 20)."""
    import sqlite3
    bag = tmp_path / "locked"
    rosbags_sqlite3_bag(bag)
    before = (bag / "metadata.yaml").read_text()
    holder = sqlite3.connect(next(bag.glob("*.db3")), isolation_level=None)
    holder.execute("PRAGMA journal_mode=DELETE")
    holder.execute("BEGIN EXCLUSIVE")
    try:
        res = subprocess.run(["ros2", "bag", "reindex", str(bag)], env=ros_env(1),
                             capture_output=True, text=True, timeout=60)
    finally:
        holder.execute("ROLLBACK")
        holder.close()
    assert res.returncode == 1 and "is locked by another program" in res.stderr, res
    assert len(res.stderr.strip().splitlines()) == 1 and "Traceback" not in res.stderr
    assert (bag / "metadata.yaml").read_text() == before


@pytest.mark.light
def test_an_mcap_file_whose_channel_id_means_two_topics_is_skipped_with_a_warning(tmp_path):
    """A file whose /js channel reuses /chatter's id: its /chatter messages were read as
    JointStates on /js, without a word."""
    from mcap.writer import Writer
    bag = tmp_path / "dup"
    bag.mkdir()
    with open(bag / "dup_0.mcap", "wb") as f:
        w = Writer(f)
        w.start("ros2", "test")
        s1 = w.register_schema("std_msgs/msg/String", "ros2msg", b"string data")
        s2 = w.register_schema("sensor_msgs/msg/JointState", "ros2msg", b"float64[] position")
        first = w.register_channel("/chatter", "cdr", s1)
        for k in range(5):
            w.add_message(first, k, b"\0\1\0\0\2\0\0\0a\0", k)
        channels = w._Writer__channels  # (crafted: the next channel gets id 1 again)
        kept = channels.pop(first)
        again = w.register_channel("/js", "cdr", s2)
        channels.setdefault(first, kept)
        assert again == first
        for k in range(5, 8):
            w.add_message(again, k, b"\0\1\0\0\0\0\0\0", k)
        w.finish()
    res = subprocess.run(["ros2", "bag", "reindex", str(bag)], env=ros_env(1),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 0, res
    assert "channel id 1 is defined twice (/chatter and /js)" in res.stderr, res.stderr
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["message_count"] == 0 and not meta["topics_with_message_count"] or all(
        t["message_count"] == 0 for t in meta["topics_with_message_count"]), meta
