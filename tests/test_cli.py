"""The ros2 command line end to end: the user's commands against real nodes."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import yaml
from conftest import REPO
from rosproc import fresh_domain, ros_env
from sensor_msgs.msg import JointState

import gso_msgs_py as contract


def ros2(ros, *args, timeout=60, check=False):
    res = subprocess.run(["ros2", *args], env=ros_env(ros.domain), capture_output=True,
                         text=True, timeout=timeout)
    if check:
        assert res.returncode == 0, (res.stdout, res.stderr)
    return res


def wait_node(ros, name, timeout=30):
    return ros.probe.spin_until(
        lambda: name in [n for n, _ in ros.probe.node.get_node_names_and_namespaces()], timeout)


def test_param_set_get_describe_through_ros2_like_ros2cli(ros):
    ros.start("gso_controller", "homeokinetic", {"mode": "realtime", "n_sensors": 3})
    assert wait_node(ros, "homeokinetic")
    ok = ros2(ros, "param", "set", "/homeokinetic", "gamma", "0.05")
    assert ok.returncode == 0 and ok.stdout.strip() == "Set parameter successful"
    bad = ros2(ros, "param", "set", "/homeokinetic", "gamma", "-1.0")
    assert bad.stderr.startswith("Setting parameter failed: ") and "gamma" in bad.stderr
    assert bad.returncode == 0  # as ros2cli: the refusal is reported, the command succeeded
    get = ros2(ros, "param", "get", "/homeokinetic", "gamma")
    assert get.stdout.strip() == "Double value is: 0.05"
    desc = ros2(ros, "param", "describe", "/homeokinetic", "gamma").stdout
    assert "Parameter name: gamma" in desc and "Min value: 0.0" in desc
    listing = ros2(ros, "param", "list", "/homeokinetic").stdout
    # with a node name no header, as ros2param prints it (the header: for all nodes)
    assert listing.startswith("  ") and "  eps_c\n" in listing
    dump = yaml.safe_load(ros2(ros, "param", "dump", "/homeokinetic").stdout)
    assert dump["/homeokinetic"]["ros__parameters"]["gamma"] == 0.05
    missing = ros2(ros, "param", "get", "/nobody", "gamma")
    assert missing.returncode == 1 and "Node not found" in missing.stderr


def test_topic_echo_once_prints_a_sensor_message_as_yaml(ros):
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    assert wait_node(ros, "sim_bridge")
    res = ros2(ros, "topic", "echo", "--once", "/sensors", check=True)
    assert res.stdout.endswith("---\n")
    msg = yaml.safe_load(res.stdout.removesuffix("---\n"))
    assert msg["name"] == ["axis1_z", "axis2_z", "axis3_z"]
    assert len(msg["position"]) == 3 and set(msg["header"]["stamp"]) == {"sec", "nanosec"}
    assert "\nposition:\n- " in res.stdout  # block style, as ros2cli
    field = ros2(ros, "topic", "echo", "--once", "/odom", "--field", "child_frame_id")
    assert field.stdout.startswith("base_link")
    csv = ros2(ros, "topic", "echo", "--once", "/sensors", "--csv").stdout.strip().split(",")
    # sec, nanosec, frame_id, names, positions, and the empty velocity and effort arrays as
    # empty fields (as rosidl_runtime_py's message_to_csv; they were dropped, columns shifted)
    assert len(csv) == 1 + 1 + 1 + 3 + 3 + 1 + 1 and csv[-2:] == ["", ""], csv


@pytest.mark.solo
def test_topic_hz_reports_about_100_hz_for_the_motor_command_in_realtime(ros):
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "twowheeled"})
    ros.start("gso_controller", "homeokinetic", {"mode": "realtime", "use_sim_time": True,
                                                 "n_sensors": 2})
    assert wait_node(ros, "homeokinetic") and wait_node(ros, "sim_bridge")
    time.sleep(1.0)
    res = ros2(ros, "topic", "hz", "/motors", "--duration", "4", check=True)
    rates = [float(line.split(":")[1]) for line in res.stdout.splitlines()
             if line.startswith("average rate:")]
    assert rates, res.stdout
    assert 50 < rates[-1] < 150, res.stdout  # loose: shared machine


def test_node_list_info_topic_list_service_list_and_interface_show(ros):
    ros.start("gso_controller", "homeokinetic", {"mode": "realtime", "n_sensors": 3})
    assert wait_node(ros, "homeokinetic")
    assert "/homeokinetic" in ros2(ros, "node", "list").stdout.split()
    info = ros2(ros, "node", "info", "/homeokinetic").stdout
    assert "  Subscribers:\n" in info and "/sensors: sensor_msgs/msg/JointState" in info
    topics = ros2(ros, "topic", "list", "-t").stdout
    assert "/motors [sensor_msgs/msg/JointState]" in topics
    assert "/homeokinetic/save" in ros2(ros, "service", "list").stdout.split()
    call = ros2(ros, "service", "call", "/homeokinetic/save", "std_srvs/srv/Trigger").stdout
    assert "response:" in call and "no state_file set" in call
    info = ros2(ros, "service", "info", "/homeokinetic/save").stdout  # (it was refused)
    assert info.splitlines() == ["Type: std_srvs/srv/Trigger", "Clients count: 0",
                                 "Services count: 1"], info
    show = ros2(ros, "interface", "show", "sensor_msgs/msg/JointState").stdout
    assert "float64[] position" in show


def test_launch_starts_all_nodes_and_sigint_stops_them_all(ros):
    # (gamma in exponent form: rcl reads it as the double it is, as under the real launch)
    proc = subprocess.Popen(["ros2", "launch", "gso_experiments", "scenario.launch.yaml",
                             "scenario:=twowheeled_cross_motor", "mode:=lockstep",
                             "gamma:=5e-2"], env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        for name in ("sim_bridge", "homeokinetic", "teacher"):
            assert wait_node(ros, name), name
        assert ros2(ros, "param", "get", "/homeokinetic", "gamma").stdout.strip() == \
            "Double value is: 0.05"
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    pids = [int(line.split("pid [")[1].split("]")[0]) for line in out.splitlines()
            if "process started with pid" in line]
    assert len(pids) == 3, out
    for pid in pids:  # no orphan left behind
        with pytest.raises(ProcessLookupError):
            os.kill(pid, 0)
    assert out.count("process has finished cleanly") == 3, out
    assert "[homeokinetic-2]" in out  # output prefixed with the process name


def test_every_line_on_the_screen_is_whole_while_processes_talk_start_and_end(ros, tmp_path):
    """(The launcher's own lines - started, finished - were written in two pieces, the
    text and then its newline, while other processes' lines were being written: once
    seen in a run of the suite, '... finished cleanly [pid N][echo-2] B2 zz'.)"""
    quick = "".join(f"- executable: {{cmd: 'sh -c \"sleep 0.{k % 10}\"', name: q{k}, "
                    f"output: screen}}\n" for k in range(60))
    (tmp_path / "talk.sh").write_text("i=0; while [ $i -lt 40000 ]; do i=$((i+1)); "
                                      "echo L$i; done\n")
    (tmp_path / "t.launch.yaml").write_text(
        f"launch:\n- executable: {{cmd: 'sh {tmp_path / 'talk.sh'}', name: talker, "
        "output: screen}\n" + quick)
    env = {**ros_env(ros.domain), "ROS_LOG_DIR": str(tmp_path / "logs")}
    res = subprocess.run(["ros2", "launch", str(tmp_path / "t.launch.yaml")], env=env,
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-500:]
    whole = re.compile(r"(\[talker-1\] L\d+|\[INFO\] \[[\w-]+\]: [^\[]*(\[pid \d+\]|"
                       r"\[\d+\])|\[INFO\] \[launch\]: .*)")
    broken = [line for line in res.stdout.splitlines() if not whole.fullmatch(line)]
    assert not broken, broken[:5]
    assert res.stdout.count("[talker-1] L") == 40000
    assert res.stdout.count("process has finished cleanly") == 61


def record_joint_states(ros, bag, sent: list, *flags: str) -> subprocess.CompletedProcess:
    """`ros2 bag record -o bag /probe_data` (plus flags) while `sent` goes out as
    JointStates at ~100 Hz, then SIGINT: the recorder's exit code and output."""
    rec = subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), *flags, "/probe_data"],
                           env=ros_env(ros.domain), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, start_new_session=True)
    pub = ros.probe.node.create_publisher(JointState, "/probe_data", contract.RELIABLE)
    assert ros.probe.spin_until(lambda: pub.get_subscription_count() > 0, 30)
    for k, values in enumerate(sent):
        pub.publish(contract.vector_msg(values, ["a", "b", "c"], k * 10_000_000))
        ros.probe.spin_for(0.01)
    ros.probe.spin_for(1.0)
    os.killpg(rec.pid, signal.SIGINT)
    out, _ = rec.communicate(timeout=30)
    ros.probe.node.destroy_publisher(pub)
    return subprocess.CompletedProcess(rec.args, rec.returncode, out)


def test_bag_record_writes_mcap_that_reads_back_with_the_same_messages(ros, tmp_path):
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory
    bag = tmp_path / "bag"
    sent = [[k * 0.5, -k, 1e-9 * k] for k in range(50)]
    record_joint_states(ros, bag, sent)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert meta["storage_identifier"] == "mcap" and meta["message_count"] == 50
    with open(bag / "bag_0.mcap", "rb") as f:
        got = [list(msg.position) for *_, msg in make_reader(
            f, decoder_factories=[DecoderFactory()]).iter_decoded_messages()]
    assert got == sent
    info = ros2(ros, "bag", "info", str(bag)).stdout
    assert "Topic: /probe_data | Type: sensor_msgs/msg/JointState | Count: 50" in info
    import re  # rosbag2's layout: nanosecond times, the service lines
    assert re.search(r"^Duration: {10}\d+\.\d{9}s$", info, re.M), info
    assert re.search(r"^Start: {13}\w{3} [ \d]\d \d{4} \d\d:\d\d:\d\d\.\d{9} "
                     r"\(\d{10}\.\d{9}\)$", info, re.M), info
    assert "\nService:           0\nService information: " in info
    assert info.startswith("\nFiles:             bag_0.mcap\nBag size:          ")
    assert_rosbag2_v9(meta)
    assert_mcap_as_rosbag2_writes_it(bag / "bag_0.mcap", meta)


QOS_KEYS = ["history", "depth", "reliability", "durability", "deadline", "lifespan",
            "liveliness", "liveliness_lease_duration", "avoid_ros_namespace_conventions"]


def assert_rosbag2_v9(meta: dict, wall_time: bool = True) -> None:
    """What rosbag2_storage (Jazzy, yaml.hpp and qos.cpp) needs to decode version 9:
    every field present with its type; offered_qos_profiles a list of QoS maps whose
    policies are names; durations {sec, nsec}; times in nanoseconds."""
    assert meta["version"] == 9
    for key in ("storage_identifier", "compression_format", "compression_mode", "ros_distro"):
        assert isinstance(meta[key], str), key
    assert isinstance(meta["duration"]["nanoseconds"], int)
    assert isinstance(meta["starting_time"]["nanoseconds_since_epoch"], int)
    if wall_time:
        assert meta["starting_time"]["nanoseconds_since_epoch"] > 1.5e18  # ns, epoch
    assert isinstance(meta["relative_file_paths"], list) and meta["files"]
    for f in meta["files"]:
        assert set(f) == {"path", "starting_time", "duration", "message_count"}
    assert meta["custom_data"] in (None, {})
    for t in meta["topics_with_message_count"]:
        md = t["topic_metadata"]
        assert isinstance(t["message_count"], int)
        assert md["type_description_hash"].startswith("RIHS01_"), md
        profiles = md["offered_qos_profiles"]
        assert isinstance(profiles, list) and profiles, md  # not the v8 string
        for q in profiles:
            assert list(q) == QOS_KEYS, q
            assert q["reliability"] in ("reliable", "best_effort", "system_default")
            assert q["durability"] in ("volatile", "transient_local", "system_default")
            assert q["history"] in ("keep_last", "keep_all", "system_default", "unknown")
            assert set(q["deadline"]) == {"sec", "nsec"}


def assert_mcap_as_rosbag2_writes_it(path, meta: dict) -> None:
    """rosbag2's MCAP plugin: a `rosbag2` metadata record holding the serialized
    metadata, channel metadata offered_qos_profiles and topic_type_hash, one schema per
    type."""
    from mcap.reader import make_reader
    with open(path, "rb") as f:
        reader = make_reader(f)
        summary = reader.get_summary()
        records = list(reader.iter_metadata())
    assert [r.name for r in records] == ["rosbag2"]
    inner = yaml.safe_load(records[0].metadata["serialized_metadata"])
    assert inner["version"] == 9 and inner["message_count"] == meta["message_count"]
    types = [s.name for s in summary.schemas.values()]
    assert len(types) == len(set(types))
    for ch in summary.channels.values():
        assert yaml.safe_load(ch.metadata["offered_qos_profiles"])[0]["reliability"]
        assert ch.metadata["topic_type_hash"].startswith("RIHS01_")


@pytest.mark.ros  # the whole node stack through `ros2 launch`
@pytest.mark.timeout(600)  # (a hang guard: ~1.5 min idle, four times that seen under load)
@pytest.mark.solo
@pytest.mark.slow
def test_demo_runs_shortened_and_writes_all_outputs(ros, tmp_path):
    out = tmp_path / "demo"
    res = subprocess.run([sys.executable, "-m", "gso_experiments.demo", "--minutes", "0.5",
                          "--out", str(out), "--video-seconds", "2", "--domain",
                          str(ros.domain)],  # (its own domain: 1 + pid % 100 could be
                         capture_output=True, text=True, timeout=400)  # another test's)
    assert res.returncode == 0, res.stdout + res.stderr
    summary = json.loads((out / "summary.json").read_text())
    assert summary["simulated_s"] >= 29.9
    # reliable and drained: normally none is missing (the bridge starts paused until the
    # monitor is connected); a monitor starved of CPU for > ~1 s at ~1 kHz can lose samples
    # from the writers' 1000-deep history - reported by the demo, bounded here
    assert summary["missing_steps"] <= 0.05 * 3000, summary["missing_runs"]
    # the simulation stands still while `ros2 param set` runs: the change is at 15 s, give
    # or take the steps until the pause arrives (it was at 30 s once: the command took more
    # than the 7 s of wall the rest of the run lasted on a loaded machine)
    assert 15.0 <= summary["switch_s"] <= 16.0, summary["switch_s"]
    assert summary["after"]["teaching_error"] is not None  # gamma was raised at run time
    assert (out / "demo.png").stat().st_size > 10_000
    assert (out / "robot.mp4").stat().st_size > 1_000
    assert (out / "bag" / "metadata.yaml").exists()
    assert "ros2 param set /homeokinetic gamma" in res.stdout + res.stderr
    replay_the_demo_bag(ros, out / "bag")


@pytest.mark.parametrize("how", ["SIGTERM", "SIGHUP", "SIGKILL"])
def test_a_demo_stopped_from_outside_leaves_no_process_of_its_stack(ros, tmp_path, how):
    """(A SIGTERM - `kill`, a CI time limit - or a closed terminal ended the demo and left
    its launch, bag recorder and three nodes running, the lock-step stack at full speed
    for good; SIGKILL too.) A SIGKILLed demo's children get SIGTERM from the parent-death
    signal (a launcher whose stop handler deadlocked on its Event missed it: StopFlag)."""
    from processes import alive, descendants, start_time
    out = tmp_path / "demo"
    demo = subprocess.Popen([sys.executable, "-m", "gso_experiments.demo", "--minutes", "3",
                             "--out", str(out), "--domain", str(ros.domain)],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True)
    tree: dict[int, int | None] = {}  # pid -> start time (a pid is reused: pid_max 32768)

    def look() -> None:
        for pid in descendants(demo.pid):
            tree.setdefault(pid, start_time(pid))

    def left() -> list[str]:
        """The command lines of the demo's processes still running (the CLI's daemon
        outlives the commands, as ros2cli's does)."""
        running = []
        for pid, started in tree.items():
            try:
                cmd = Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ")
            except OSError:
                continue
            if alive(pid) and start_time(pid) == started and b"gso_ros2cli.daemon" not in cmd:
                running.append(cmd.decode(errors="replace")[:200])
        return running
    try:
        deadline = time.monotonic() + 120
        while time.monotonic() < deadline and demo.poll() is None:
            look()
            log = (out / "launch.log").read_text() if (out / "launch.log").exists() else ""
            if log.count("process started") >= 3 and (out / "bag").exists():
                break
            time.sleep(0.2)
        time.sleep(2.0)  # (running: the monitor connected, the bridge unpaused)
        look()
        assert demo.poll() is None and len(tree) >= 5, (tree, demo.poll())  # launch, bag, 3
        demo.send_signal(getattr(signal, how))
        said = demo.communicate(timeout=90)[0]
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline and left():
            time.sleep(0.2)
        assert not left(), (left(), said)
    finally:
        demo.kill()
        demo.wait()
    if how == "SIGKILL":
        assert demo.returncode == -signal.SIGKILL
        return
    assert demo.returncode == 130 and "demo: stopped" in said and "Traceback" not in said, said
    assert (out / "bag" / "metadata.yaml").exists()  # (the recording was finished)


def replay_the_demo_bag(ros, bag) -> None:
    """`ros2 bag play` of the demo's bag (its first 4 s: --playback-duration): a subscriber
    receives those /sensors messages, in order, and the replay takes the recorded time.
    At the recorded rate (~700 Hz) the player offers depth 10 as rosbag2's does, so a
    reader starved of CPU for more than ~15 ms loses samples, as with rosbag2: normally
    none is missing (bounded at 1 % here, as the demo bounds its monitor).
    `test_bag_play_replays_every_message_in_order_with_the_recorded_spacing` checks every
    message of a slower bag."""
    from mcap.reader import make_reader
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert_rosbag2_v9(meta)
    with open(bag / meta["relative_file_paths"][0], "rb") as f:
        recorded = [m.log_time for _, ch, m in make_reader(f).iter_messages(
            log_time_order=True) if ch.topic == "/sensors"]
    assert len(recorded) > 1000
    # from where the stream is dense: a recorder that subscribes early also holds the
    # bridge's first readings, published before it was paused to wait for the monitor
    dense = next(i for i in range(len(recorded) - 1) if recorded[i + 1] - recorded[i] < 1e8)
    offset = (recorded[dense] - recorded[0]) / 1e9
    recorded = [t for t in recorded[dense:] if t - recorded[dense] <= 4e9]
    assert len(recorded) > 500
    got, arrivals = [], []

    def keep(_sub, msg):
        got.append(contract.stamp_ns(msg.header.stamp))
        arrivals.append(time.monotonic())
    sub = ros.probe.node.create_subscription(JointState, "/sensors", lambda m: None, QoSProfile(
        depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    proc = play(ros, bag, "--topics", "/sensors", "--start-offset", f"{offset:.9f}",
                "--playback-duration", "4")
    expected = (recorded[-1] - recorded[0]) / 1e9
    end = time.monotonic() + 60 + 3 * expected  # drained, not spun: keeps up with ~1 kHz
    while len(got) < len(recorded) and time.monotonic() < end:
        if not contract.drain([sub], keep):
            time.sleep(0.001)
    proc.communicate(timeout=30)
    contract.drain([sub], keep)
    assert 0.99 * len(recorded) <= len(got) <= len(recorded) + 1, (len(got), len(recorded))
    assert got == sorted(set(got)), "in order, each once"
    took = arrivals[-1] - arrivals[0]
    assert 0.7 * expected < took < 1.5 * expected + 0.5, (took, expected)


def test_param_load_applies_a_params_file_and_topic_pub_delivers_a_message(ros, tmp_path):
    ros.start("gso_controller", "homeokinetic", {"mode": "realtime", "n_sensors": 3})
    assert wait_node(ros, "homeokinetic")
    f = tmp_path / "p.yaml"
    f.write_text("/homeokinetic:\n  ros__parameters:\n    gamma: 0.2\n    eps_a: 0.05\n")
    res = ros2(ros, "param", "load", "/homeokinetic", str(f))
    assert res.stdout.splitlines() == ["Set parameter gamma successful",  # as ros2param
                                       "Set parameter eps_a successful"], res
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.2
    for text in ("/homeokinetic:\n  ros__parameters: {gamma: [unclosed\n", "- a list\n",
                 "/homeokinetic: 3\n"):
        f.write_text(text)
        res = ros2(ros, "param", "load", "/homeokinetic", str(f))
        assert res.returncode == 1 and len(res.stderr.strip().splitlines()) == 1, res.stderr
        assert "Traceback" not in res.stderr
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.2
    # nested names flatten as ros2param's (rclpy's reader): deep.deeper.x, one line each
    # (it was a traceback, and nothing applied)
    f.write_text("/homeokinetic:\n  ros__parameters:\n    gamma: 0.3\n"
                 "    deep: {deeper: {x: 1}}\n")
    res = ros2(ros, "param", "load", "/homeokinetic", str(f))
    assert res.stdout.splitlines() == ["Set parameter gamma successful"], res
    assert res.stderr.startswith("Set parameter deep.deeper.x failed"), res.stderr
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.3
    # only the node's sections: another node's is never applied (it was, "successful")
    f.write_text("/sim_bridge:\n  ros__parameters: {use_sim_time: true, gamma: 5.0}\n")
    res = ros2(ros, "param", "load", "/homeokinetic", str(f))
    assert res.returncode == 1 and "does not contain parameters for /homeokinetic" in \
        res.stderr, res
    f.write_text("/sim_bridge:\n  ros__parameters: {gamma: 5.0}\n"
                 "/**/homeokinetic:\n  ros__parameters: {gamma: 0.4}\n"
                 "/**:\n  ros__parameters: {gamma: 0.6, eps_a: 0.04}\n")
    res = ros2(ros, "param", "load", "/homeokinetic", str(f))
    assert res.stdout.splitlines() == ["Set parameter gamma successful",
                                       "Set parameter eps_a successful"], res
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.6  # (file order)
    assert ros.probe.get_parameter("homeokinetic", "eps_a") == 0.04
    # values YAML reads as no parameter type are the text, refused by the node's type
    # check (they were TypeError tracebacks in the request)
    for text in ("{}", "!!binary AA==", "a: b: c"):
        res = ros2(ros, "param", "set", "/homeokinetic", "gamma", text)
        assert res.returncode == 0 and "Traceback" not in res.stderr, res
        assert "Setting parameter failed: Wrong parameter type" in res.stderr, res
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.6
    got = []
    ros.probe.node.create_subscription(JointState, "/probe_in", got.append, contract.RELIABLE)
    res = ros2(ros, "topic", "pub", "--once", "/probe_in", "sensor_msgs/msg/JointState",
               "{name: [a, b], position: [0.5, -0.25]}")
    assert res.returncode == 0 and "publishing #1" in res.stdout
    assert ros.probe.spin_until(lambda: got, 10)
    assert list(got[0].name) == ["a", "b"] and list(got[0].position) == [0.5, -0.25]
    bad = ros2(ros, "topic", "pub", "--once", "/probe_in", "sensor_msgs/msg/JointState",
               "{nope: 1}")
    assert bad.returncode == 1 and "has no field 'nope'" in bad.stderr


def record_probe_bag(ros, bag, n=40, spacing=0.025):
    """A bag of n JointState messages `spacing` s apart on /probe_data and one latched
    String on /probe_latched, recorded by `ros2 bag record`."""
    from std_msgs.msg import String
    rec = subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), "/probe_data",
                            "/probe_latched"], env=ros_env(ros.domain), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, start_new_session=True)
    node = ros.probe.node
    pub = node.create_publisher(JointState, "/probe_data", contract.RELIABLE)
    latched = node.create_publisher(String, "/probe_latched", contract.LATCHED_QOS)
    latched.publish(String(data="the arena"))
    assert ros.probe.spin_until(lambda: pub.get_subscription_count() > 0 and
                                latched.get_subscription_count() > 0, 30)
    ros.probe.spin_for(0.5)
    for k in range(n):
        pub.publish(contract.vector_msg([float(k)], ["k"], k * 10_000_000))
        ros.probe.spin_for(spacing)
    ros.probe.spin_for(0.5)
    os.killpg(rec.pid, signal.SIGINT)
    rec.communicate(timeout=30)
    node.destroy_publisher(pub)
    node.destroy_publisher(latched)


def play(ros, bag, *flags):
    return subprocess.Popen(["ros2", "bag", "play", str(bag), *flags], env=ros_env(ros.domain),
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)


@pytest.mark.solo
def test_bag_play_replays_every_message_in_order_with_the_recorded_spacing(ros, tmp_path):
    from rclpy.qos import QoSProfile
    from rosgraph_msgs.msg import Clock
    bag = tmp_path / "bag"
    record_probe_bag(ros, bag)
    node = ros.probe.node
    got, stamps = [], []

    def keep(msg):
        got.append(msg.position[0])
        stamps.append(time.monotonic())
    node.create_subscription(JointState, "/replayed", keep, QoSProfile(depth=1000))
    clocks = []
    node.create_subscription(Clock, "/clock", clocks.append, 100)
    # (no -d: the player waits until its publishers match the subscribers the graph shows)
    proc = play(ros, bag, "--remap", "/probe_data:=/replayed", "--clock", "50",
                "--wait-for-all-acked", "10000")  # (the last messages reach us before it ends)
    assert ros.probe.spin_until(lambda: len(got) >= 40, 40), got
    out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0, out
    assert got == [float(k) for k in range(40)]  # every message, in order
    gaps = np.diff(stamps)
    assert 0.6 * 0.025 < np.median(gaps) < 1.6 * 0.025, gaps  # the recorded spacing
    assert clocks and clocks[-1].clock.sec > 1_000_000_000  # bag (recording) time
    # twice the rate: half the spacing; --topics leaves the others out
    got.clear(), stamps.clear()
    proc = play(ros, bag, "--rate", "2", "--remap", "/probe_data:=/replayed", "--topics",
                "/probe_data", "--wait-for-all-acked", "10000")
    assert ros.probe.spin_until(lambda: len(got) >= 40, 40)
    proc.communicate(timeout=30)
    assert 0.6 * 0.0125 < np.median(np.diff(stamps)) < 1.6 * 0.0125


def test_bag_play_replays_latched_topics_latched_and_plays_a_window(ros, tmp_path):
    """(The spacing itself: the test above, alone on the machine.)"""
    from rclpy.qos import QoSProfile
    from std_msgs.msg import String
    bag = tmp_path / "bag"
    record_probe_bag(ros, bag)
    node = ros.probe.node
    # a latched topic replays latched: a subscriber that comes after its message was
    # played (while the player still plays the rest, slowed down) still gets it
    late = []
    proc = play(ros, bag, "--rate", "0.2", "-d", "0.5")
    ros.probe.spin_for(3.0)
    node.create_subscription(String, "/probe_latched", late.append, contract.LATCHED_QOS)
    assert ros.probe.spin_until(lambda: late, 10) and late[0].data == "the arena"
    os.killpg(proc.pid, signal.SIGINT)
    proc.communicate(timeout=30)
    # rosbag2's window: from 0.5 s into the bag, for 0.25 s (~10 of the 25 ms messages)
    got = []
    node.create_subscription(JointState, "/replayed", lambda m: got.append(m.position[0]),
                             QoSProfile(depth=1000))
    proc = play(ros, bag, "--remap", "/probe_data:=/replayed", "--topics", "/probe_data",
                "--start-offset", "0.5", "--playback-duration", "0.25",
                "--wait-for-all-acked", "10000")
    out, _ = proc.communicate(timeout=30)
    ros.probe.spin_for(0.3)
    assert proc.returncode == 0 and got and 10 <= got[0] <= 22 and 4 <= len(got) <= 12, \
        (got, out)
    assert got == [float(k) for k in range(int(got[0]), int(got[0]) + len(got))]
    # --playback-until-nsec: the messages logged up to that time since epoch (was refused)
    from mcap.reader import make_reader
    with open(next(bag.glob("*.mcap")), "rb") as f:
        times = sorted(m.log_time for _, c, m in make_reader(f).iter_messages()
                       if c.topic == "/probe_data")
    until = times[len(times) // 3]
    got.clear()
    proc = play(ros, bag, "--remap", "/probe_data:=/replayed", "--topics", "/probe_data",
                "--playback-until-nsec", str(until), "--wait-for-all-acked", "10000")
    out, _ = proc.communicate(timeout=30)
    ros.probe.spin_for(0.3)
    assert proc.returncode == 0 and len(got) == sum(t <= until for t in times), (got, out)


def test_bag_record_splits_by_size_and_records_by_type(ros, tmp_path):
    """`-b BYTES` (files of at most that many bytes of messages) and `--topic-types`
    (every topic of a type), as rosbag2 records (both were refused)."""
    bag = tmp_path / "bag"
    sent = [[float(k), 0.0, 0.0] for k in range(60)]
    res = record_joint_states(ros, bag, sent, "-b", "1500", "--topic-types",
                              "sensor_msgs/msg/JointState")
    assert res.returncode == 0, res.stdout
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    files = meta["files"]
    assert len(files) >= 3 and sum(f["message_count"] for f in files) == \
        meta["message_count"] >= 59, meta
    sizes = [f["message_count"] for f in files[:-1]]
    assert max(sizes) - min(sizes) <= 1, sizes  # (equal messages: equal files)
    # --topic-types alone selects by type (the recorder's own filter, as rosbag2's)
    import argparse

    from gso_ros2cli import bag as bag_cli
    from gso_ros2cli.bag import recordable
    parser = argparse.ArgumentParser()
    bag_cli.add_parser(parser.add_subparsers())
    args = parser.parse_args(["bag", "record", "--topic-types", "sensor_msgs/msg/JointState"])
    assert recordable("/a", args, 1, "sensor_msgs/msg/JointState")
    assert not recordable("/b", args, 1, "std_msgs/msg/String")


def test_bag_play_start_paused_waits_for_resume_and_loop_plays_again(ros, tmp_path):
    from rclpy.qos import QoSProfile
    from std_srvs.srv import Trigger
    bag = tmp_path / "bag"
    record_probe_bag(ros, bag, n=10, spacing=0.01)
    got = []
    ros.probe.node.create_subscription(JointState, "/probe_data", got.append,
                                       QoSProfile(depth=1000))
    proc = play(ros, bag, "--start-paused", "--loop")
    try:
        ros.probe.spin_for(3.0)
        assert got == []  # paused
        assert ros.probe.call(Trigger, "/rosbag2_player/resume", Trigger.Request()).success
        assert ros.probe.spin_until(lambda: len(got) >= 25, 30)  # more than one pass
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=30)
    assert proc.returncode == 0 and "Traceback" not in out, out


def test_bag_record_filters_as_rosbag2_does_splits_by_duration_and_logs_sim_time(ros, tmp_path):
    """-a: every topic with a publisher, hidden ones only with --include-hidden-topics, a
    topic with only subscribers not at all; -x and --exclude-topics take topics out; -d
    splits the bag into files; --use-sim-time: log times from /clock, and nothing written
    before the first (rosbag2 #1378: messages stamped 0, and a race between the recorder's
    time source and its subscriptions, a suite run's failure)."""
    from mcap.reader import make_reader
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    bag = tmp_path / "bag"
    rec = subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), "-a", "-x", "probe_b",
                            "--exclude-topics", "/probe_c", "-d", "1", "--use-sim-time"],
                           env=ros_env(ros.domain), stdout=subprocess.PIPE,
                           stderr=subprocess.STDOUT, text=True, start_new_session=True)
    node = ros.probe.node
    pubs = {t: node.create_publisher(String, t, contract.RELIABLE)
            for t in ("/probe_a", "/probe_b", "/probe_c", "/_hidden/probe")}
    node.create_subscription(String, "/only_subscribed", lambda m: None, 10)
    clock = node.create_publisher(Clock, "/clock", 10)
    assert ros.probe.spin_until(lambda: pubs["/probe_a"].get_subscription_count() > 0, 30)
    ros.probe.spin_for(1.0)
    for k in range(250):  # 2.5 s of wall time; sim time from 1000 s, 10 ms a step
        if k >= 30:  # (before the first /clock nothing is written, as rosbag2: no time 0)
            clock.publish(Clock(clock=contract.time_from_ns(1000 * 10**9 + k * 10**7)))
        for pub in pubs.values():
            pub.publish(String(data=str(k)))
        ros.probe.spin_for(0.01)
    os.killpg(rec.pid, signal.SIGINT)
    out, _ = rec.communicate(timeout=30)
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    assert_rosbag2_v9(meta, wall_time=False)
    topics = {t["topic_metadata"]["name"] for t in meta["topics_with_message_count"]}
    assert "/probe_a" in topics and "/clock" in topics, topics
    assert not topics & {"/probe_b", "/probe_c", "/_hidden/probe", "/only_subscribed"}, topics
    assert len(meta["relative_file_paths"]) >= 2, meta["files"]  # -d 1: split
    assert sum(f["message_count"] for f in meta["files"]) == meta["message_count"]
    start = meta["starting_time"]["nanoseconds_since_epoch"]
    assert 1000 * 10**9 <= start < 1003 * 10**9, start  # sim time, not wall time
    with open(bag / meta["relative_file_paths"][0], "rb") as f:
        first = next(m for _, ch, m in make_reader(f).iter_messages(log_time_order=True)
                     if ch.topic == "/probe_a")
    assert int(first.data[8:].split(b"\0")[0]) >= 30  # (CDR: header, length, the text)
    for name in meta["relative_file_paths"]:
        with open(bag / name, "rb") as f:
            assert sum(1 for _ in make_reader(f).iter_messages()) > 0


@pytest.mark.slow
def test_the_everyday_commands_answer_as_ros2cli_and_alike_ten_times(ros, tmp_path):
    """Against a running stack (realtime at a quarter of real time: the graph is what is
    asked, and the CPU goes to the other worker's tests): discovery answers the same 10
    times; topic info -v, echo's formatting and QoS flags, service type, param list's
    headers, topic pub's header auto, pkg executables, interface package."""
    proc = subprocess.Popen(["ros2", "launch", "gso_experiments", "scenario.launch.yaml",
                             "real_time_factor:=0.25"],
                            env=ros_env(ros.domain), stdout=subprocess.DEVNULL,
                            stderr=subprocess.DEVNULL, start_new_session=True)
    try:
        for name in ("homeokinetic", "sim_bridge", "teacher"):
            assert wait_node(ros, name, 60)
        answers = [ros2(ros, "node", "list", check=True).stdout for _ in range(10)]
        # (the test's own node, /probe, is part of the graph too)
        assert set(answers) == {"/homeokinetic\n/probe\n/sim_bridge\n/teacher\n"}, \
            answers
        info = ros2(ros, "topic", "info", "-v", "/motors", check=True).stdout
        assert info.startswith("Type: sensor_msgs/msg/JointState\n\nPublisher count: 1\n\n")
        assert "Node name: homeokinetic" in info and "Reliability: BEST_EFFORT" in info, info
        assert info.count("QoS profile:") == 1 + info.count("Endpoint type: SUBSCRIPTION")
        echo = ros2(ros, "topic", "echo", "--once", "--no-arr", "/sensors", check=True).stdout
        assert "position: '<sequence type: double, length: 3>'" in echo, echo
        echo = ros2(ros, "topic", "echo", "--once", "--qos-reliability", "reliable",
                    "--field", "name", "/sensors", "--timeout", "5").stdout
        assert echo == "", echo  # a reliable reader does not match a best-effort writer
        echo = ros2(ros, "topic", "echo", "--once", "--qos-reliability", "best_effort",
                    "--field", "name", "/sensors", check=True).stdout
        # (a field that is not a message prints as Python prints it, as ros2topic)
        assert echo.startswith("['axis1_z', 'axis2_z', 'axis3_z']\n---"), echo
        assert ros2(ros, "service", "type", "/sim_bridge/pause",
                    check=True).stdout == "std_srvs/srv/SetBool\n"
        every = ros2(ros, "param", "list", check=True).stdout
        one = ros2(ros, "param", "list", "/homeokinetic", check=True).stdout
        assert "/homeokinetic:\n" in every and "/sim_bridge:\n" in every
        assert not one.startswith("/") and "  gamma\n" in one
        assert "gso_controller homeokinetic\n" in ros2(ros, "pkg", "executables",
                                                       "gso_controller", check=True).stdout
        assert "std_srvs/srv/Trigger" in ros2(ros, "interface", "package", "std_srvs").stdout
        got = []
        ros.probe.node.create_subscription(JointState, "/stamped", got.append, 10)
        ros2(ros, "topic", "pub", "--once", "/stamped", "sensor_msgs/msg/JointState",
             "{header: auto, name: [a]}", check=True)
        assert ros.probe.spin_until(lambda: got, 10)
        assert got[0].header.stamp.sec > 1_000_000_000  # 'auto': stamped now
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(timeout=40)


@pytest.mark.light  # one process at a time, that exits at start
def test_a_wrong_start_up_parameter_is_one_line_and_exit_2(ros):
    res = subprocess.run(["ros2", "run", "gso_controller", "homeokinetic", "--ros-args", "-p",
                          "gamma:=500.0", "-p", "n_sensors:=3"], env=ros_env(ros.domain),
                         capture_output=True, text=True, timeout=60)
    assert res.returncode == 2, res
    lines = (res.stdout + res.stderr).strip().splitlines()
    assert len(lines) == 1 and "gamma" in lines[0] and "Traceback" not in lines[0], lines


NESTED_NODE = """
import rclpy, time
from gso_msgs_py.dds import use_loopback_profile
use_loopback_profile()
rclpy.init()
node = rclpy.create_node("nested")
node.declare_parameter("deep.deeper.x", 1)
node.declare_parameter("deep.y", "text")
node.declare_parameter("top", 0.5)
rclpy.spin(node)
"""


def test_param_dump_nests_dotted_names_as_ros2param(ros):
    """(`a.b.c: 1` flat, and no empty line at the end: ros2param nests them and prints
    one.)"""
    import sys
    proc = subprocess.Popen([sys.executable, "-c", NESTED_NODE], env=ros_env(ros.domain),
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)
    try:
        assert wait_node(ros, "nested")
        out = ros2(ros, "param", "dump", "/nested", check=True).stdout
        params = yaml.safe_load(out)["/nested"]["ros__parameters"]
        assert params["deep"] == {"deeper": {"x": 1}, "y": "text"} and params["top"] == 0.5
        assert out.endswith("\n\n") and not out.endswith("\n\n\n"), repr(out[-20:])
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(10)


def test_topic_pub_waits_for_a_subscriber_restamps_and_takes_ros2clis_flags(ros):
    """(`--once` with no subscriber published after 10 s where ros2cli waits, saying so;
    `header: auto` kept its first stamp; -p, -n, --keep-alive were missing.)"""
    log = ros.tmp / "pub.out"
    with open(log, "w") as f:
        proc = subprocess.Popen(
            ["ros2", "topic", "pub", "-t", "3", "-r", "20", "-p", "2", "-n", "stamper",
             "--keep-alive", "0.5", "/stamped", "sensor_msgs/msg/JointState",
             "{header: auto, name: [a]}"],
            env=ros_env(ros.domain), stdout=f, stderr=subprocess.STDOUT, text=True,
            start_new_session=True)
    try:
        assert wait_node(ros, "stamper"), "-n names the publishing node"
        # (the subscriber comes only once the publisher says it waits for one)
        assert ros.probe.spin_until(lambda: "Waiting for" in log.read_text(), 30), \
            log.read_text()
        ros.probe.spin_for(1.0)
        assert proc.poll() is None, "it waits for a subscriber, without a limit"
        got = []
        ros.probe.node.create_subscription(JointState, "/stamped", got.append, 10)
        assert ros.probe.spin_until(lambda: proc.poll() is not None and len(got) == 3, 30)
        out = log.read_text()
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGINT)
            proc.wait(10)
    # (as ros2topic: the waiting line once a second, then the loop begins)
    head, _, rest = out.partition("publisher: beginning loop\n")
    assert rest and set(head.splitlines()) == {
        "Waiting for at least 1 matching subscription(s)..."}, out
    assert "publishing #2:" in out and "publishing #1:" not in out  # -p 2: every second one
    stamps = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in got]
    assert len(set(stamps)) == 3 and stamps == sorted(stamps)  # stamped at every publish


@pytest.mark.light  # in the test process
def test_the_qos_choices_written_out_for_the_parser_are_rclpys():
    from gso_ros2cli.topic import QOS_CHOICES
    from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSPresetProfiles, ReliabilityPolicy
    assert QOS_CHOICES == {"profile": tuple(QoSPresetProfiles.short_keys()),
                           "history": tuple(HistoryPolicy.short_keys()),
                           "reliability": tuple(ReliabilityPolicy.short_keys()),
                           "durability": tuple(DurabilityPolicy.short_keys())}


@pytest.mark.light
def test_ros2_in_a_shell_that_did_not_source_activate_is_one_line_naming_it():
    """(The venv's `ros2` there ended every command, `--help` too, in a traceback:
    ModuleNotFoundError: No module named 'gso_msgs_py'.)"""
    ros2 = REPO / ".venv" / "bin" / "ros2"
    if not ros2.exists() or "gso_ros2cli" not in ros2.read_text():
        pytest.skip("not the fallback ros2 of this checkout's venv")
    for args in (["node", "list"], ["--help"], ["run", "gso_controller", "homeokinetic"]):
        res = subprocess.run([str(ros2), *args], env={"PATH": "/usr/bin:/bin", "HOME": "/tmp"},
                             capture_output=True, text=True, timeout=60)
        assert res.returncode == 1 and res.stdout == "", (args, res)
        assert res.stderr.splitlines() == [
            "ros2: this shell has no ROS 2 environment (AMENT_PREFIX_PATH is not set): run "
            f"'source {REPO / 'ros_ws' / 'activate'}' first"], (args, res.stderr)


@pytest.mark.light
@pytest.mark.parametrize("argv, says", [
    (["bag", "record", "-o", "B", "/a//b"], "Invalid topic name '/a//b': topic name must not "
     "contain repeated '/'"),
    (["bag", "record", "-o", "B", "/../x"], "Invalid topic name '/../x'"),
    (["bag", "record", "-o", "a" * 300, "/x"], "File name too long"),
    (["run", "gso_controller", "homeokinetic", "--ros-args", "-r", "__node:=a-b"],
     "--ros-args: Couldn't parse remap rule: '-r __node:=a-b'"),
])
def test_hostile_command_lines_are_one_line_not_a_traceback(tmp_path, argv, says):
    """(Each was a traceback, or - /a//b - accepted with nothing ever recorded.)"""
    res = subprocess.run(["ros2", *argv], env=ros_env(fresh_domain()), cwd=tmp_path,
                         capture_output=True, text=True, timeout=60)
    assert res.returncode in (1, 2) and says in res.stderr, res
    assert "Traceback" not in res.stderr and not (tmp_path / "B").exists(), res.stderr


@pytest.mark.light
def test_pkg_xml_and_interface_packages_answer_as_ros2cli():
    """(Both verbs were refused.) The manifest or one tag's text; the packages with
    interfaces, by name, or those with services."""
    env = ros_env(fresh_domain())

    def run(*argv):
        return subprocess.run(["ros2", *argv], env=env, capture_output=True, text=True,
                              timeout=60)
    assert run("pkg", "xml", "gso_controller", "-t", "name").stdout == "gso_controller\n"
    xml = run("pkg", "xml", "gso_controller").stdout
    assert xml.startswith('<package format="3">') and xml.rstrip().endswith("</package>")
    res = run("pkg", "xml", "no_such_pkg")
    assert res.returncode == 1 and res.stderr.strip() == "Package not found"
    packages = run("interface", "packages").stdout.split()
    assert packages == sorted(packages) and {"std_msgs", "sensor_msgs", "std_srvs"} <= \
        set(packages)
    with_services = run("interface", "packages", "-s").stdout.split()
    assert "std_srvs" in with_services and "std_msgs" not in with_services


@pytest.mark.light  # one short process at a time
def test_bag_list_names_the_storages_it_has_as_ros2bag_does():
    """`ros2 bag list storage [-v]` (was refused): the two storages this recorder writes, by
    the names and descriptions rosbag2's plugins give; no compressor; a wrong kind exit 2."""
    env = ros_env(fresh_domain())

    def run(*args):
        return subprocess.run(["ros2", "bag", "list", *args], env=env, capture_output=True,
                              text=True, timeout=60)
    assert run("storage").stdout == "mcap\nsqlite3\n"
    verbose = run("storage", "-v").stdout
    assert verbose.startswith("available storage plugins are:\nname: mcap\n\t"), verbose
    assert "\ttype: rosbag2_storage_plugins::SqliteStorage\n" in verbose
    assert run("compressor").stdout == ""
    bad = run("codecs")
    assert bad.returncode == 2 and "invalid choice: 'codecs'" in bad.stderr


def test_bag_record_pauses_resumes_keeps_custom_data_and_filters_types_leaves_and_late_topics(
        ros, tmp_path):
    """rosbag2's --start-paused (nothing written until /rosbag2_recorder/resume; a Trigger
    here), --custom-data (metadata custom_data, the last value of a key wins),
    --exclude-topic-types, --ignore-leaf-topics (a topic nobody subscribes to), and
    --no-discovery (a topic that appears after the first second is not recorded)."""
    from std_msgs.msg import Int32, String
    from std_srvs.srv import Trigger
    node = ros.probe.node
    env = ros_env(ros.domain)
    bags = {k: tmp_path / k for k in ("paused", "types", "fixed")}
    common = ["--include-unpublished-topics"]
    recs = {k: subprocess.Popen(["ros2", "bag", "record", "-o", str(bags[k]), *args, *common],
                                env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                                text=True, start_new_session=True)
            for k, args in (("paused", ["--start-paused", "--custom-data", "a=1", "b=x",
                                        "a=2", "--node-name", "rec_p", "/p_text"]),
                            ("types", ["-e", "/p_.*", "--exclude-topic-types",
                                       "std_msgs/msg/Int32", "--ignore-leaf-topics",
                                       "--node-name", "rec_t"]),
                            ("fixed", ["--no-discovery", "-e", "/p_(text|number|late)",
                                       "--node-name", "rec_f"]))}
    try:
        text = node.create_publisher(String, "/p_text", contract.RELIABLE)
        number = node.create_publisher(Int32, "/p_number", contract.RELIABLE)
        node.create_subscription(String, "/p_text", lambda m: None, 10)  # (not a leaf)
        node.create_subscription(Int32, "/p_number", lambda m: None, 10)
        leaf = node.create_publisher(String, "/p_leaf", contract.RELIABLE)
        assert ros.probe.spin_until(lambda: text.get_subscription_count() >= 3, 30)
        ros.probe.spin_for(1.5)  # (the no-discovery recorder's first second is over)
        late = node.create_publisher(String, "/p_late", contract.RELIABLE)
        for k in range(100):
            if k == 50:
                assert ros.probe.call(Trigger, "/rec_p/resume", Trigger.Request()).success
            for pub in (text, leaf, late):
                pub.publish(String(data=str(k)))
            number.publish(Int32(data=k))
            ros.probe.spin_for(0.02)
        ros.probe.spin_for(0.5)
    finally:
        for rec in recs.values():
            os.killpg(rec.pid, signal.SIGINT)
        outs = {k: rec.communicate(timeout=30)[0] for k, rec in recs.items()}
    meta = {k: yaml.safe_load((b / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
            for k, b in bags.items()}
    counts = {k: {t["topic_metadata"]["name"]: t["message_count"]
                  for t in m["topics_with_message_count"]} for k, m in meta.items()}
    assert 0 < counts["paused"].get("/p_text", 0) <= 52, (counts, outs["paused"])
    assert meta["paused"]["custom_data"] == {"a": "2", "b": "x"}
    # (/p_leaf and /p_late: no subscriber but this recorder - the others do not take them)
    assert set(counts["types"]) == {"/p_text"}, counts["types"]
    assert "/p_text" in counts["fixed"] and "/p_late" not in counts["fixed"], counts["fixed"]


def test_bag_play_clock_topics_and_qos_overrides_as_rosbag2(ros, tmp_path):
    """--clock-topics: a /clock update, at the message's log time, as each message of those
    topics is played (none for the others); --qos-profile-overrides-path: the player offers
    the file's QoS on its topic (reliable here, recorded best effort: with -w every message
    arrives, the last one too, before the player ends); a bad file is one line, exit 1."""
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from rosgraph_msgs.msg import Clock
    from std_msgs.msg import String
    bag = tmp_path / "bag"
    env = ros_env(ros.domain)
    rec = subprocess.Popen(["ros2", "bag", "record", "-o", str(bag), "/c_a", "/c_b"], env=env,
                           stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                           start_new_session=True)
    node = ros.probe.node
    best_effort = QoSProfile(depth=10, reliability=ReliabilityPolicy.BEST_EFFORT)
    pubs = {t: node.create_publisher(String, t, best_effort) for t in ("/c_a", "/c_b")}
    assert ros.probe.spin_until(lambda: all(p.get_subscription_count() for p in pubs.values()),
                                30)
    for k in range(10):
        for p in pubs.values():
            p.publish(String(data=str(k)))
        ros.probe.spin_for(0.05)
    ros.probe.spin_for(1.5)
    os.killpg(rec.pid, signal.SIGINT)
    rec.wait(30)
    overrides = tmp_path / "qos.yaml"
    overrides.write_text("/c_a:\n  reliability: reliable\n  depth: 100\n")
    clocks, got = [], []
    node.create_subscription(Clock, "/clock", clocks.append, 100)
    node.create_subscription(String, "/c_a", got.append,
                             QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE))
    play = subprocess.Popen(["ros2", "bag", "play", str(bag), "--clock-topics", "c_a",
                             "--qos-profile-overrides-path", str(overrides), "-w", "10000"],
                            env=env,
                            stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
                            start_new_session=True)
    offered = []
    assert ros.probe.spin_until(lambda: offered.extend(
        i for i in node.get_publishers_info_by_topic("/c_a")
        if i.node_name == "rosbag2_player") or offered, 30)
    assert ros.probe.spin_until(lambda: play.poll() is not None, 60), "the play ends"
    ros.probe.spin_for(0.5)
    assert offered[0].qos_profile.reliability == ReliabilityPolicy.RELIABLE
    meta = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    recorded = {t["topic_metadata"]["name"]: t["message_count"]
                for t in meta["topics_with_message_count"]}
    # (on a loaded machine the recorder may have missed the first message: what it holds)
    assert recorded["/c_a"] >= 8 and recorded["/c_b"] >= 8, recorded
    assert len(got) == recorded["/c_a"] and len(clocks) == recorded["/c_a"], (
        len(got), len(clocks), recorded, play.stdout.read())
    stamps = [contract.stamp_ns(c.clock) for c in clocks]
    assert stamps == sorted(stamps) and stamps[0] > 10**18  # (log times: wall clock, ns)
    overrides.write_text("/c_a: {reliability: sometimes}\n")
    bad = subprocess.run(["ros2", "bag", "play", str(bag), "--qos-profile-overrides-path",
                          str(overrides)], env=env, capture_output=True, text=True, timeout=60)
    assert bad.returncode == 1 and "reliability: 'sometimes': not one of" in bad.stderr, \
        bad.stderr
    assert "Traceback" not in bad.stderr
