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
