"""`ros2 bag` under faults: a recorder killed with SIGKILL, a write error, damaged and
incomplete bags. What was written stays readable (by mcap's own stream reader, not only
ours) and counted; every fault is one line, never a traceback."""
from __future__ import annotations

import os
import resource
import signal
import subprocess
import time

import numpy as np
import pytest
import yaml
from mcap.records import Message
from mcap.stream_reader import StreamReader
from rclpy.serialization import serialize_message
from rosproc import ros_env
from sensor_msgs.msg import JointState
from test_cli import ros2

import gso_msgs_py as contract


def readable(path) -> int:
    """Messages mcap's stream reader gets out of a file, up to where it breaks."""
    n = 0
    with open(path, "rb") as f:
        try:
            for record in StreamReader(f).records:
                n += isinstance(record, Message)
        except Exception:  # noqa: BLE001 - a file cut short ends the count
            pass
    return n


def meta_of(bag) -> dict:
    return yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]


def recorder(ros, bag, preexec=None, *flags: str) -> subprocess.Popen:
    return subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), *flags, "/probe_data"],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True,
                            preexec_fn=preexec)


def publish(ros, n: int, width: int = 1, seed: int = 0) -> None:
    """n JointState messages of `width` random values at ~100 Hz on /probe_data, once the
    recorder listens."""
    rng = np.random.default_rng(seed)
    pub = ros.probe.node.create_publisher(JointState, "/probe_data", contract.RELIABLE)
    assert ros.probe.spin_until(lambda: pub.get_subscription_count() > 0, 30)
    ros.probe.spin_for(0.5)
    for k in range(n):
        pub.publish(contract.vector_msg(rng.standard_normal(width).tolist(),
                                        [f"j{i}" for i in range(width)], k * 10_000_000))
        ros.probe.spin_for(0.01)
    ros.probe.node.destroy_publisher(pub)


def one_line(text: str) -> str:
    lines = text.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in text, text
    return lines[0]


@pytest.mark.slow
def test_a_recorder_killed_with_sigkill_leaves_a_counted_readable_bag(ros, tmp_path):
    """(Killed after 6 s, the recorder left a 0-byte .mcap and no metadata.yaml: ~800
    messages lost.) Chunks and metadata.yaml are written every second."""
    bag = tmp_path / "bag"
    rec = recorder(ros, bag)
    publish(ros, 300)
    time.sleep(2.5)  # the last chunk's second passes
    os.killpg(rec.pid, signal.SIGKILL)
    rec.communicate(timeout=30)
    assert readable(bag / "bag_0.mcap") == 300
    assert meta_of(bag)["message_count"] == 300
    info = ros2(ros, "bag", "info", str(bag))
    assert info.returncode == 0 and "Count: 300 |" in info.stdout, info
    # the player reads the unfinished file as a stream: every message, one warning
    got = []
    ros.probe.node.create_subscription(JointState, "/probe_data", got.append,
                                       contract.RELIABLE)
    play = subprocess.Popen(["ros2", "bag", "play", str(bag), "-w", "0"],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    assert ros.probe.spin_until(lambda: play.poll() is not None, 60)
    _, err = play.communicate()
    assert play.returncode == 0
    assert "bag_0.mcap is not finished" in one_line(err)
    ros.probe.spin_for(0.5)
    assert len(got) == 300
    # reindex makes metadata.yaml again from the file alone
    (bag / "metadata.yaml").unlink()
    hint = ros2(ros, "bag", "info", str(bag))
    assert hint.returncode == 1 and "ros2 bag reindex" in one_line(hint.stderr)
    again = ros2(ros, "bag", "reindex", str(bag))
    assert again.returncode == 0, again
    assert meta_of(bag)["message_count"] == 300
    assert meta_of(bag)["topics_with_message_count"][0]["topic_metadata"]["type"] == \
        "sensor_msgs/msg/JointState"


def test_a_closed_terminal_finishes_the_recording_and_stops_the_player_cleanly(ros, tmp_path):
    """SIGHUP (the terminal closed) is a stop like Ctrl-C for record and play: the bag is
    finished (its .mcap has its summary, metadata counts every message), exit 0."""
    from mcap.reader import make_reader
    bag = tmp_path / "bag"
    rec = recorder(ros, bag)
    publish(ros, 100)
    time.sleep(0.5)
    os.killpg(rec.pid, signal.SIGHUP)
    _, err = rec.communicate(timeout=30)
    assert rec.returncode == 0 and "Traceback" not in err, err
    assert meta_of(bag)["message_count"] == 100
    with open(bag / "bag_0.mcap", "rb") as f:  # finished: the summary is there
        assert make_reader(f).get_summary().statistics.message_count == 100
    play = subprocess.Popen(["ros2", "bag", "play", str(bag), "-l"], env=ros_env(ros.domain),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True)
    time.sleep(2.0)
    os.killpg(play.pid, signal.SIGHUP)
    _, err = play.communicate(timeout=30)
    assert play.returncode == 0 and "Traceback" not in err, (play.returncode, err)

@pytest.mark.parametrize("storage", ["mcap", "sqlite3"])
def test_a_write_error_stops_the_recording_with_one_line_and_keeps_what_was_written(
        ros, tmp_path, storage):
    """(`ulimit -f` mid-recording: a traceback, no metadata, 0 readable messages; sqlite3:
    a traceback and metadata.yaml with `files: []` beside the .db3.)"""
    bag = tmp_path / "bag"
    limit = 96 * 1024

    def small_files():
        resource.setrlimit(resource.RLIMIT_FSIZE, (limit, limit))
    rec = recorder(ros, bag, small_files, "-s", storage)
    # ~0.5 MB of random doubles: far beyond the limit (sqlite3: smaller messages, as its
    # write-ahead log grows by whole pages at every commit, once a second)
    publish(ros, 400, width=64 if storage == "mcap" else 8)
    try:
        _, err = rec.communicate(timeout=30)
    except subprocess.TimeoutExpired:
        os.killpg(rec.pid, signal.SIGINT)
        pytest.fail("the recorder went on after the write error: " + rec.communicate()[1])
    assert rec.returncode == 1
    line = one_line(err)
    assert "Writing" in line and ("File too large" in line or "disk I/O error" in line), line
    if storage == "mcap":
        kept = readable(bag / "bag_0.mcap")
    else:
        import sqlite3
        with sqlite3.connect(f"file:{bag / 'bag_0.db3'}?mode=ro", uri=True) as db:
            kept = db.execute("SELECT COUNT(*) FROM messages").fetchone()[0]
    assert kept > 0 and meta_of(bag)["message_count"] == kept
    suffix = {"mcap": "mcap", "sqlite3": "db3"}[storage]
    assert [f["path"] for f in meta_of(bag)["files"]] == [f"bag_0.{suffix}"]


@pytest.fixture
def good_bag(tmp_path):
    """A finished two-file bag of 20 JointState messages on /probe_data, written by the
    fallback's own writer."""
    from gso_ros2cli.bag import SplitWriter, write_metadata
    bag = tmp_path / "bag"
    bag.mkdir()
    writer = SplitWriter(bag, max_ns=10**9)
    writer.add_topic("/probe_data", "sensor_msgs/msg/JointState", [], "")
    for k in range(20):
        data = serialize_message(contract.vector_msg([float(k)], ["k"], k))
        writer.write("/probe_data", data, 10**18 + k * 10**8)  # 1 s per file: 2 files
    meta = writer.finish()
    # and a topic of a type not installed here (as a bag from another robot has)
    alien = dict(meta["topics_with_message_count"][0], message_count=0)
    alien["topic_metadata"] = dict(alien["topic_metadata"], name="/probe_alien",
                                   type="no_such_pkg/msg/Nothing")
    meta["topics_with_message_count"].append(alien)
    write_metadata(bag, meta)
    return bag


def play_quietly(ros, bag, *flags):
    return ros2(ros, "bag", "play", str(bag), *flags)


def test_damaged_bags_play_what_is_readable_with_one_warning_each(ros, good_bag):
    plain = play_quietly(ros, good_bag)
    assert plain.returncode == 0
    assert "no_such_pkg/msg/Nothing is not installed" in one_line(plain.stderr)
    files = meta_of(good_bag)["relative_file_paths"]
    assert files == ["bag_0.mcap", "bag_1.mcap"]
    only_known = ("--topics", "/probe_data")
    # a file cut in half: the messages before the cut play
    path = good_bag / "bag_0.mcap"
    path.write_bytes(path.read_bytes()[: path.stat().st_size // 2])
    cut = play_quietly(ros, good_bag, *only_known)
    assert cut.returncode == 0 and "bag_0.mcap is not finished" in one_line(cut.stderr)
    # a zero-byte file
    path.write_bytes(b"")
    empty = play_quietly(ros, good_bag, *only_known)
    assert empty.returncode == 0 and "bag_0.mcap is empty" in one_line(empty.stderr)
    # a split file that is gone: the other plays
    path.unlink()
    gone = play_quietly(ros, good_bag, *only_known)
    assert gone.returncode == 0 and "bag_0.mcap, listed in metadata.yaml, is missing" in \
        one_line(gone.stderr)
    info = ros2(ros, "bag", "info", str(good_bag))
    assert info.returncode == 0 and "bag_1.mcap" in info.stdout


@pytest.mark.parametrize("text", ["", "[1, 2", "\0\xff", "{}", "rosbag2_bagfile_information: 3",
                                  "rosbag2_bagfile_information: {relative_file_paths: []}"])
def test_a_bad_metadata_file_is_one_line_for_info_and_play(ros, good_bag, text):
    (good_bag / "metadata.yaml").write_text(text)
    for verb in ("info", "play"):
        res = ros2(ros, "bag", verb, str(good_bag))
        assert res.returncode == 1, (verb, res)
        assert "is not a rosbag2 metadata file" in one_line(res.stderr)


def test_record_into_a_folder_that_cannot_be_made_is_one_line(ros, tmp_path):
    blocker = tmp_path / "a_file"
    blocker.write_text("x")
    res = ros2(ros, "bag", "record", "-o", str(blocker / "bag"), "/probe_data", timeout=30)
    assert res.returncode == 1
    assert "Cannot create the output folder" in one_line(res.stderr)


def test_record_filters_service_events_and_all_as_rosbag2():
    """(`record -a --include-hidden-topics` took service-introspection topics too;
    rosbag2 records them only with --all-services.)"""
    import argparse

    from gso_ros2cli import bag
    parser = argparse.ArgumentParser()
    bag.add_parser(parser.add_subparsers())
    event = ("/sim_bridge/pause/_service_event", "std_srvs/srv/SetBool_Event")
    every = parser.parse_args(["bag", "record", "-a", "--include-hidden-topics"])
    assert bag.recordable("/_hidden", every, 1, "std_msgs/msg/String")
    assert not bag.recordable(*event[:1], every, 1, event[1])
    services = parser.parse_args(["bag", "record", "-a", "--all-services"])
    assert bag.recordable(*event[:1], services, 1, event[1])
    # -a wins over -e (it recorded only the regex's topics)
    both = parser.parse_args(["bag", "record", "-a", "-e", "^/only"])
    assert bag.recordable("/other", both, 1) and bag.recordable("/only_this", both, 1)
    regex = parser.parse_args(["bag", "record", "-e", "^/only"])
    assert not bag.recordable("/other", regex, 1) and bag.recordable("/only_this", regex, 1)
    # a hidden topic named on the command line needs --include-hidden-topics too (it was
    # recorded without; rosbag2's TopicFilter checks hidden names after the lists)
    named = parser.parse_args(["bag", "record", "/_hidden", "/shown"])
    assert not bag.recordable("/_hidden", named, 1) and bag.recordable("/shown", named, 1)
    named_hidden = parser.parse_args(["bag", "record", "/_hidden", "--include-hidden-topics"])
    assert bag.recordable("/_hidden", named_hidden, 1)
    assert not bag.recordable("/_hidden", named_hidden, 0)  # no publisher: as rosbag2


def test_bag_info_topic_names_and_service_counts(ros, tmp_path):
    """`bag info -t` (topic names only) and `-v` (each service's requests and responses,
    counted from its events as rosbag2 counts them: distinct client and sequence number)."""
    from gso_ros2cli.bag import SplitWriter, write_metadata
    from rclpy.serialization import serialize_message
    from std_msgs.msg import String
    from std_srvs.srv import SetBool
    bag = tmp_path / "svc"
    bag.mkdir()
    w = SplitWriter(bag, 0)
    w.add_topic("/chatter", "std_msgs/msg/String", [], "")
    w.add_topic("/pause/_service_event", "std_srvs/srv/SetBool_Event", [], "")
    w.write("/chatter", serialize_message(String(data="x")), 10**18)
    t = 10**18
    for seq, kinds in ((1, (0, 1, 2, 3)), (2, (0, 1)), (3, (1,))):  # 3 requests, 1 answered
        for kind in kinds:
            event = SetBool.Event()
            event.info.event_type, event.info.sequence_number = kind, seq
            event.info.client_gid = list(range(16))
            t += 1000
            w.write("/pause/_service_event", serialize_message(event), t)
    write_metadata(bag, w.finish())
    names = ros2(ros, "bag", "info", str(bag), "-t")
    assert names.returncode == 0 and names.stdout == "/chatter\n", names
    verbose = ros2(ros, "bag", "info", str(bag), "-v")
    assert "Service information: Service: /pause | Type: std_srvs/srv/SetBool | Request " \
           "Count: 3 | Response Count: 1 | Serialization Format: cdr" in verbose.stdout, verbose
    plain = ros2(ros, "bag", "info", str(bag))
    assert "Event Count: 7" in plain.stdout and "Messages:          1" in plain.stdout, plain
    # the event's schema (no .srv file holds it) is written out from its fields; the
    # file's messages are the events (mcap_ros2's parser refuses names with '_', as
    # rosbag2's own event schemas are named, so rclpy decodes them here)
    from mcap.reader import make_reader
    from rclpy.serialization import deserialize_message
    with open(bag / "svc_0.mcap", "rb") as f:
        reader = make_reader(f)
        schemas = {s.name: s for s in reader.get_summary().schemas.values()}
        kinds = [deserialize_message(m.data, SetBool.Event).info.event_type
                 for _s, c, m in reader.iter_messages() if c.topic == "/pause/_service_event"]
    text = schemas["std_srvs/srv/SetBool_Event"].data.decode()
    assert text.startswith("service_msgs/ServiceEventInfo info\nstd_srvs/SetBool_Request[<=1]")
    assert "MSG: std_srvs/SetBool_Response\nbool success\nstring message" in text
    assert kinds == [0, 1, 2, 3, 0, 1, 1]


def test_a_single_mcap_file_is_a_bag_for_info_and_play(ros, good_bag):
    """(rosbag2 opens a .mcap file given alone; it was refused.)"""
    path = good_bag / "bag_1.mcap"
    info = ros2(ros, "bag", "info", str(path))
    assert info.returncode == 0, info
    assert "Files:             bag_1.mcap" in info.stdout and "Count: 10 |" in info.stdout
    assert f"Bag size:          {path.stat().st_size / 1024:.1f} KiB" in info.stdout
    play = ros2(ros, "bag", "play", str(path))
    assert play.returncode == 0 and play.stderr == "", play
