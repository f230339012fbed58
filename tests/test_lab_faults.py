"""The faults a lab produces (issue 10), each over real processes and real DDS:
README launches in both modes, stalled teachers, state files that are damaged or
not ours, sizes, stamps, closed terminals and killed launchers, ints for doubles,
DDS on loopback only."""
from __future__ import annotations

import os
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock
from rosproc import diagnostics, ros_env
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray
from std_srvs.srv import Trigger

import gso_msgs_py as contract
from gso_controller import state_file
from gso_controller.homeokinesis import Homeokinetic

# every scenario once through the one launch file, the modes shared out (each mode of the
# teachers' pairing is also checked bit for bit in test_equivalence.py)
SCENARIO_RUNS = [("spherical_free", "realtime"), ("spherical_distal", "lockstep"),
                 ("spherical_reward_speed", "realtime"), ("spherical_reward_spin", "lockstep"),
                 ("twowheeled_motor_teaching", "lockstep"), ("twowheeled_cross_motor", "realtime"),
                 ("ant_free", "realtime")]  # (a guest: robot mjcf, sized by its model)
PERIOD = 10_000_000


class Watch:
    """What the probe sees: /clock, C (one per step), diagnostics."""

    def __init__(self, ros):
        node = ros.probe.node
        self.ros, self.clock, self.c, self.diags = ros, [], [], []
        node.create_subscription(Clock, "/clock", self.clock.append, 10)
        node.create_subscription(Float64MultiArray, "/homeokinetic/C", self.c.append,
                                 contract.MONITOR_QOS)
        node.create_subscription(DiagnosticArray, "/diagnostics", self.diags.append, 50)

    def sim_time(self) -> float:
        return contract.stamp_ns(self.clock[-1].clock) / 1e9 if self.clock else 0.0

    def until(self, predicate, timeout) -> bool:
        return self.ros.probe.spin_until(predicate, timeout)

    def diag(self, name="homeokinetic") -> dict:
        return diagnostics(self.diags, name)


def launch(ros, *args) -> subprocess.Popen:
    return subprocess.Popen(["ros2", "launch", "gso_experiments", *args],
                            env=ros_env(ros.domain), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)


def finish(proc: subprocess.Popen, sig=signal.SIGINT, timeout=40) -> str:
    if proc.poll() is None:
        os.kill(proc.pid, sig)
    try:
        out, _ = proc.communicate(timeout=timeout)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.communicate(timeout=5)
    return out


def started_pids(out: str) -> list[int]:
    return [int(line.split("pid [")[1].split("]")[0]) for line in out.splitlines()
            if "process started with pid" in line]


def gone(pids, timeout=20.0) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        alive = []
        for pid in pids:
            try:
                os.kill(pid, 0)
                alive.append(pid)
            except ProcessLookupError:
                pass
        if not alive:
            return True
        time.sleep(0.1)
    return False


def files(folder: Path) -> list[str]:
    """What is in a test's folder, but the node logs."""
    return sorted(p.name for p in folder.iterdir() if p.suffix != ".log")


def controller(ros, params: dict):
    return ros.start("gso_controller", "homeokinetic", params)


def hosted(ros, controller_params: dict, bridge_params: dict | None = None):
    """The controller (and the bridge) in the test process, beside the probe: where the
    test is about what they say and do, not about their processes."""
    from gso_controller.controller_node import HomeokineticNode
    from gso_sim_bridge.bridge_node import SimBridge
    nodes = [("homeokinetic", HomeokineticNode, controller_params)]
    if bridge_params is not None:
        nodes.append(("sim_bridge", SimBridge, bridge_params))
    return ros.host(*nodes)


def exits_with_one_line(proc, timeout=40.0) -> tuple[int, str]:
    end = time.monotonic() + timeout
    while proc.alive() and time.monotonic() < end:
        time.sleep(0.1)
    rc = proc.stop()
    out = proc.output()
    assert "Traceback" not in out, out
    return rc, out


# ------------------------------------------------------------------ 1. stalls
@pytest.mark.parametrize("name, mode", SCENARIO_RUNS)
def test_every_scenario_launches_and_sim_time_advances(ros, name, mode):
    # gamma:=1 (an integer for a double, as users type it) where guidance runs in real time
    extra = ["gamma:=1"] if mode == "realtime" and not name.endswith("_free") else []
    proc = launch(ros, "scenario.launch.yaml", f"scenario:={name}", f"mode:={mode}", *extra)
    watch = Watch(ros)
    try:
        assert watch.until(lambda: watch.sim_time() >= 2.0, 90), \
            f"sim time stuck at {watch.sim_time()} s"
        if mode == "lockstep":  # every step's teaching answered, no wait expired
            assert watch.until(lambda: watch.diag().get("teaching_timeouts") == "0", 10)
    finally:
        out = finish(proc)
    assert "Traceback" not in out, out
    assert proc.returncode == 0, out


def test_a_stopped_teacher_costs_one_bounded_wait_despite_the_bridge_re_publishing(ros):
    params = {"mode": "lockstep"}
    controller(ros, {**params, "n_sensors": 3, "gamma": 0.05, "wait_for_teaching": True,
                     "teaching_wait": 1.0})
    teacher = ros.start("gso_controller", "teacher", {**params, "kind": "motor_teacher",
                                                       "n_motors": 3})
    ros.start("gso_sim_bridge", "sim_bridge", {**params, "robot": "spherical",
                                               "lockstep_timeout": 0.2})
    watch = Watch(ros)
    assert watch.until(lambda: len(watch.c) > 200, 60)
    # (a teacher starved of CPU may have missed a wait already: one more for the stop)
    before = int(watch.diag().get("teaching_timeouts", 0))
    os.kill(teacher.proc.pid, signal.SIGSTOP)  # alive but silent (the old wait restarted
    try:                                       # at every re-publication: stalled for good)
        n = len(watch.c)
        assert watch.until(lambda: len(watch.c) > n + 300, 20), "stalled"
        assert watch.until(lambda: watch.diag().get("teaching_timeouts") == str(before + 1),
                           5), (before, watch.diag())
    finally:
        os.kill(teacher.proc.pid, signal.SIGCONT)


# ------------------------------------------------------------ 2, 3. state file
def test_an_empty_state_file_is_kept_as_corrupt_n_and_the_node_runs_and_saves(ros):
    state = ros.tmp / "learned.npz"
    state.write_bytes(b"")
    (ros.tmp / "learned.npz.corrupt.1").write_bytes(b"an older damaged copy")
    left = ros.tmp / "learned.npz.k3j2ab_9.tmp"  # (atomic_file's name: 8 random characters)
    left.write_bytes(b"left by a killed save")
    os.utime(left, (time.time() - 60, time.time() - 60))  # (not a save in progress)
    proc = controller(ros, {"n_sensors": 2, "state_file": str(state)})
    assert ros.probe.spin_until(lambda: "kept as" in proc.output(), 30), proc.output()
    assert (ros.tmp / "learned.npz.corrupt.1").read_bytes() == b"an older damaged copy"
    assert (ros.tmp / "learned.npz.corrupt.2").read_bytes() == b""
    assert not left.exists()
    res = ros.probe.call(Trigger, "/homeokinetic/save", Trigger.Request())
    assert res.success and state_file.read(state).n == 2
    assert proc.alive()


@pytest.mark.light  # one process at a time, that exits at start
@pytest.mark.parametrize("what", ["yaml", "directory", "other_npz"])
def test_a_state_file_that_is_not_ours_is_refused_at_start_and_left_untouched(ros, what):
    state = ros.tmp / "state"
    if what == "yaml":
        state.write_text("homeokinetic:\n  ros__parameters:\n    gamma: 0.1\n")
    elif what == "directory":
        state.mkdir()
        (state / "notes.txt").write_text("my notes")
    else:
        with open(state, "wb") as f:
            np.savez(f, weights=np.arange(5.0))
    before = files(ros.tmp)
    content = state.read_bytes() if state.is_file() else (state / "notes.txt").read_text()
    rc, out = exits_with_one_line(controller(ros, {"n_sensors": 3, "state_file": str(state)}))
    assert rc == 2 and "left untouched" in out, out
    assert files(ros.tmp) == before
    assert content == (state.read_bytes() if state.is_file()
                       else (state / "notes.txt").read_text())


@pytest.mark.light  # one process at a time, that exits at start
def test_a_parameter_error_is_not_taken_for_file_damage(ros):
    state = ros.tmp / "learned.npz"
    Homeokinetic(3, 3).save(state)
    before = state.read_bytes()
    rc, out = exits_with_one_line(controller(ros, {"n_sensors": 3, "state_file": str(state),
                                                   "causeaware": -0.5}))
    assert rc == 2 and "causeaware" in out and "corrupt" not in out, out
    assert state.read_bytes() == before and files(ros.tmp) == ["learned.npz"]


@pytest.mark.light  # one process at a time, that exits at start
def test_a_state_file_of_another_robot_is_refused_at_start(ros):
    state = ros.tmp / "twowheeled.npz"
    Homeokinetic(2, 2).save(state)
    rc, out = exits_with_one_line(controller(ros, {"n_sensors": 3, "state_file": str(state)}))
    assert rc == 2 and "2 sensors x 2 motors" in out, out


def test_with_no_size_given_the_first_usable_sensor_message_sizes_the_controller(ros):
    """`ros2 run gso_controller homeokinetic` - the first command a user types - exited
    with "n_sensors is not set". Now the first sensor message gives the size (bounded:
    a message of 2000 values is refused with its reason, and so is an empty one), the
    log says what was taken, and later messages of another size are refused."""
    ctl = controller(ros, {})
    assert ros.probe.spin_until(lambda: "takes its size from the first message on "
                                "/sensors" in ctl.output(), 30), ctl.output()
    diag, c_msgs = [], []
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 10)
    ros.probe.node.create_subscription(Float64MultiArray, "/homeokinetic/C", c_msgs.append,
                                       contract.MONITOR_QOS)
    pub = ros.probe.node.create_publisher(JointState, "sensors",
                                          contract.stream_qos("realtime"))
    assert ros.probe.spin_until(lambda: pub.get_subscription_count() > 0, 30)
    def refused_for(values, reason) -> bool:  # (sent again until the reader has matched)
        for _ in range(50):
            pub.publish(contract.vector_msg(values, [], 1))
            if ros.probe.spin_until(lambda: reason in diagnostics(diag).get(
                    "last_rejection", ""), 0.5):
                return True
        return False
    assert refused_for([0.1] * 2000, "2000 values; a robot's size is 1 to 1000"), diagnostics(diag)
    assert refused_for([], "0 values; a robot's size is 1 to 1000"), diagnostics(diag)
    assert diagnostics(diag)["n_sensors"] == "from the first sensor message"
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})  # 3 sensors, 3 motors
    assert ros.probe.spin_until(lambda: "n_sensors = 3, n_motors = 3: taken from the first "
                                "sensor message" in ctl.output(), 60), ctl.output()
    assert ros.probe.spin_until(lambda: len(c_msgs) > 20, 30)
    assert [d.size for d in c_msgs[-1].layout.dim] == [3, 3]
    assert ros.probe.spin_until(lambda: diagnostics(diag).get("n_sensors") == "3", 10)
    # another size: refused (sent again until counted - a best-effort reading of the
    # realtime stream may be replaced by the bridge's next one before it is taken, as a
    # suite run saw once)
    before = int(diagnostics(diag)["rejected_sensor_messages"])
    for k in range(20):
        pub.publish(contract.vector_msg([0.1, 0.2], [], 10**12 + k))
        if ros.probe.spin_until(lambda: int(diagnostics(diag)["rejected_sensor_messages"])
                                > before, 1.0):
            break
    assert int(diagnostics(diag)["rejected_sensor_messages"]) > before, diagnostics(diag)
    assert "expected 3 values, got 2" in diagnostics(diag)["last_rejection"], diagnostics(diag)
    assert ctl.alive()


def test_a_first_message_the_mapping_cannot_take_is_refused_with_the_reason_said_once(ros):
    """No n_sensors, sensor_scale of 2 values, a robot of 3: every message is refused
    with the reason (the controller is not rebuilt for each), the log says it once."""
    ctl = controller(ros, {"sensor_scale": [1.0, 2.0]})
    diag = []
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diag.append, 10)
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    assert ros.probe.spin_until(lambda: int(diagnostics(diag).get(
        "rejected_sensor_messages", 0)) > 100, 60), diagnostics(diag)
    assert "sensor_scale needs 1 or 3 values, got 2" in diagnostics(diag)["last_rejection"]
    assert diagnostics(diag)["n_sensors"] == "from the first sensor message"
    assert ctl.output().count("cannot size the controller") == 1, ctl.output()


def test_a_failing_periodic_save_is_reported_retried_and_the_node_keeps_running(ros):
    blocker = ros.tmp / "not_a_folder"
    blocker.write_text("x")
    hosted(ros, {"n_sensors": 2, "use_sim_time": True, "save_period": 0.3,
                 "state_file": str(blocker / "state.npz")}, {"robot": "twowheeled"})
    watch = Watch(ros)
    assert watch.until(lambda: int(watch.diag().get("save_failures", "0")) >= 2, 60), \
        watch.diag()
    d = watch.diag()
    assert d["_level"] == 1 and "save failing" in d["_message"], d
    n = len(watch.c)
    assert watch.until(lambda: len(watch.c) > n + 100, 20)  # still learning


# ------------------------------------------------------------------ 4. shape
def test_stray_and_huge_sensor_messages_never_fix_or_break_the_size(ros):
    hosted(ros, {"n_sensors": 3, "use_sim_time": True})
    watch = Watch(ros)
    pub = ros.probe.node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
    assert watch.until(lambda: ros.probe.node.count_subscribers("sensors") > 0, 30)
    for _ in range(20):  # a stray robot's 5 values, before the bridge
        pub.publish(contract.vector_msg([0.1] * 5, [], 0))
        ros.probe.spin_for(0.02)
    for _ in range(3):  # 10^6 values (8 MB): rejected by its size, never allocated as x
        pub.publish(contract.vector_msg(np.zeros(1_000_000), [], 0))
        ros.probe.spin_for(0.2)
    assert watch.until(lambda: int(watch.diag().get("rejected_sensor_messages", "0")) >= 5,
                       10), watch.diag()
    ros.start("gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    assert watch.until(lambda: len(watch.c) > 200, 60), watch.diag()  # the real 3 values


def test_diagnostics_tell_rejected_sensor_messages_from_stale_sensors(ros):
    hosted(ros, {"n_sensors": 3, "sensor_timeout": 0.3})
    watch = Watch(ros)
    pub = ros.probe.node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
    assert watch.until(lambda: ros.probe.node.count_subscribers("sensors") > 0, 30)
    end = time.monotonic() + 3.0
    seen = {}
    while time.monotonic() < end:  # messages arrive, all of the wrong size
        pub.publish(contract.vector_msg([0.1, 0.2], [], 0))
        ros.probe.spin_for(0.01)
        seen = watch.diag() or seen
    assert seen.get("sensors_rejected") == "True" and seen.get("stale") == "False", seen
    assert "expected 3 values, got 2" in seen["_message"], seen
    assert watch.until(lambda: watch.diag().get("stale") == "True", 5)  # now nothing arrives


# -------------------------------------------------------------- 5, 9. parameters
def test_parameters_are_validated_before_the_first_step_and_ints_count_as_doubles(ros):
    hosted(ros, {"n_sensors": 3, "gamma": 1, "eps_c": 0})
    watch = Watch(ros)
    assert watch.until(lambda: ros.probe.node.count_subscribers("sensors") > 0, 30)
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 1.0
    res = ros.probe.set_parameter("homeokinetic", "causeaware", -0.5)  # no sensor seen yet
    assert not res.successful and "causeaware" in res.reason
    assert ros.probe.set_parameter("homeokinetic", "gamma", 2).successful  # an integer
    got = ros.probe.get_parameter("homeokinetic", "gamma")
    assert got == 2.0 and isinstance(got, float)


@pytest.mark.light  # one process at a time, that exits at start
@pytest.mark.parametrize("pkg, exe, params, word", [
    ("gso_controller", "homeokinetic", {"n_sensors": 3, "gamma": -1.0}, "gamma"),
    ("gso_controller", "homeokinetic", {"n_sensors": 3, "gamma": 500.0}, "gamma"),
    ("gso_controller", "homeokinetic", {"n_sensors": 3, "eps_c": "fast"}, "eps_c"),
    ("gso_sim_bridge", "sim_bridge", {"seed": -4}, "seed"),
    ("gso_controller", "teacher", {"kind": "motor_teacher", "amplitude": 3}, "amplitude"),
])
def test_a_wrong_start_parameter_ends_with_one_clear_line_and_exit_2(ros, pkg, exe, params,
                                                                     word):
    rc, out = exits_with_one_line(ros.start(pkg, exe, params))
    errors = [line for line in out.splitlines() if "[ERROR]" in line]
    assert rc == 2 and len(errors) == 1 and word in errors[0], out


# ------------------------------------------------------------------ 7. stamps
@pytest.mark.solo  # 60 readings 12 ms apart must be stepped on in real time
def test_realtime_readings_older_than_the_last_used_are_rejected_not_learned(ros):
    controller(ros, {"n_sensors": 2})  # wall clock: stamps are wall times
    watch = Watch(ros)
    pub = ros.probe.node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
    assert watch.until(lambda: ros.probe.node.count_subscribers("sensors") > 0, 30)
    t0 = time.time_ns()
    for k in range(60):
        pub.publish(contract.vector_msg([0.3, -0.2], [], t0 + k * PERIOD))
        ros.probe.spin_for(0.012)
    last = t0 + 59 * PERIOD
    # it learns from real readings (it steps on the newest at each tick: with one core kept
    # busy and a light test beside, fewer than 30 of the 60 were stepped on once; the claim
    # is what it does with the bad ones below)
    assert watch.until(lambda: len(watch.c) >= 10, 10)
    ros.probe.spin_for(0.5)
    n = len(watch.c)
    bad = [last, 0, last - 3_600 * 10**9, time.time_ns() + 100 * 10**9]  # dup, 0, past, future
    for _ in range(10):
        for stamp in bad:
            pub.publish(contract.vector_msg([0.9, 0.9], [], stamp))
            ros.probe.spin_for(0.012)
    ros.probe.spin_for(1.5)
    assert len(watch.c) == n, "learned from a reading it must reject"
    d = watch.diag()
    assert int(d["old_stamps"]) >= 10 and int(d["rejected_sensor_messages"]) >= 5, d


def test_a_bridge_reset_is_a_documented_reset_and_learning_goes_on(ros):
    hosted(ros, {"n_sensors": 3, "use_sim_time": True}, {"robot": "spherical"})
    watch = Watch(ros)
    assert watch.until(lambda: len(watch.c) > 200, 60)
    assert ros.probe.call(Trigger, "/sim_bridge/reset", Trigger.Request()).success
    assert watch.until(lambda: watch.diag().get("clock_resets") == "1", 10), watch.diag()
    n = len(watch.c)
    assert watch.until(lambda: len(watch.c) > n + 100, 20)


# ------------------------------------------------------------------ 8. processes
@pytest.mark.parametrize("sig", [signal.SIGHUP, signal.SIGKILL])
def test_a_closed_terminal_or_a_killed_launcher_takes_every_node_with_a_final_save(ros, sig):
    state = ros.tmp / "final.npz"
    proc = launch(ros, "scenario.launch.yaml", "scenario:=spherical_free", "mode:=lockstep",
                  f"state_file:={state}")
    watch = Watch(ros)
    try:
        assert watch.until(lambda: len(watch.c) > 200, 60)
        os.kill(proc.pid, sig)  # the launcher only
        out, _ = proc.communicate(timeout=40)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    pids = started_pids(out)
    assert len(pids) == 3 and gone(pids), out
    assert watch.until(lambda: state.exists(), 10)
    assert state_file.read(state).state[0] > 200  # the nodes' own final save
    if sig == signal.SIGHUP:
        assert "shutdown: saved to" in out, out


# ------------------------------------------------------------------ 11. DDS
def udp_addresses(pid: int) -> list[str]:
    """Local addresses of the UDP sockets a process holds (from /proc, no tools)."""
    inodes = set()
    for fd in Path(f"/proc/{pid}/fd").iterdir():
        try:
            link = os.readlink(fd)
        except OSError:
            continue
        if link.startswith("socket:["):
            inodes.add(link[8:-1])
    out = []
    for table in ("udp", "udp6"):
        for line in Path(f"/proc/{pid}/net/{table}").read_text().splitlines()[1:]:
            cols = line.split()
            if cols[9] in inodes:
                hexip = cols[1].split(":")[0]
                out.append(".".join(str(int(hexip[i:i + 2], 16)) for i in (6, 4, 2, 0))
                           if len(hexip) == 8 else hexip)
    return out


def test_nodes_bind_dds_to_loopback_only_even_without_activate(ros):
    env = ros_env(ros.domain)
    for var in ("FASTRTPS_DEFAULT_PROFILES_FILE", "ROS_AUTOMATIC_DISCOVERY_RANGE"):
        env.pop(var, None)  # as a node started outside `source ros_ws/activate`
    log = open(ros.tmp / "ctl.log", "w")  # noqa: SIM115
    proc = subprocess.Popen(["ros2", "run", "gso_controller", "homeokinetic", "--ros-args",
                             "-p", "n_sensors:=3"], env=env, stdout=log,
                            stderr=subprocess.STDOUT, start_new_session=True)
    try:
        watch = Watch(ros)  # and the probe (loopback too) still discovers it
        assert watch.until(lambda: ros.probe.node.count_subscribers("sensors") > 0, 30)
        addresses = udp_addresses(proc.pid)
        assert addresses and set(addresses) == {"127.0.0.1"}, addresses
    finally:
        os.killpg(proc.pid, signal.SIGINT)
        proc.wait(20)
        log.close()
