"""The homeokinetic controller node over real DDS: hosted in the test process (beside the
probe, on its context) where the process is not what is tested, a real process for the
state file across a SIGKILL and a restart."""
from __future__ import annotations

import time

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray
from rosproc import diagnostics
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from std_srvs.srv import Trigger

import gso_msgs_py as contract

PERIOD = 10_000_000


class ToyPlant:
    """Plays the bridge in lock-step: x_{t+1} = 0.9 y_t + noise; optionally also
    plays a motor teacher (teaching stamped for the step it applies to)."""

    def __init__(self, ros, n=2, seed=0, teach=None):
        self.ros, self.n, self.teach = ros, n, teach
        self.rng = np.random.default_rng(seed)
        node = ros.probe.node
        qos = contract.stream_qos("lockstep")
        self.pub = node.create_publisher(JointState, "sensors", qos)
        self.pub_teach = node.create_publisher(JointState, contract.MOTOR_TARGET,
                                               contract.TEACHING_QOS)
        node.create_subscription(JointState, "motors", self.on_motors, qos)
        self.k = 0
        self.x = 0.05 * self.rng.uniform(-1, 1, n)
        self.answers: list[tuple[int, np.ndarray]] = []
        self.targets: dict[int, np.ndarray] = {}  # step -> target (a resend sends it again)
        self.limit = 0

    def send(self):
        stamp = self.k * PERIOD
        if self.teach is not None:
            target = self.teach(self.k)
            self.targets[self.k] = target
            self.pub_teach.publish(contract.vector_msg(target, [], stamp))
        self.pub.publish(contract.vector_msg(self.x, [f"x{i}" for i in range(self.n)], stamp))

    def on_motors(self, msg):
        stamp = contract.stamp_ns(msg.header.stamp)
        if stamp != self.k * PERIOD:
            return
        y = np.array(msg.position)
        self.answers.append((stamp, y))
        self.k += 1
        self.x = 0.9 * y + 0.05 * self.rng.uniform(-1, 1, self.n)
        if self.k < self.limit:
            self.send()

    def run(self, steps, timeout=90):
        self.limit = steps
        # the first message may be lost before discovery completes: resend until answered
        ready = self.ros.probe.spin_until(
            lambda: self.ros.probe.node.count_subscribers("sensors") > 0, 30)
        assert ready, "controller did not come up"
        self.ros.probe.spin_for(0.3)
        end = time.monotonic() + timeout
        self.send()
        while self.k < steps and time.monotonic() < end:
            k0 = self.k
            if not self.ros.probe.spin_until(lambda k0=k0: self.k > k0, 1.0):
                self.send()  # lost (e.g. before discovery completed): send again
        return self.answers


BASE = {"mode": "lockstep", "use_sim_time": False, "n_sensors": 2}


def start_controller(ros, **params):
    """`ros2 run gso_controller homeokinetic` as a process."""
    return ros.start("gso_controller", "homeokinetic", {**BASE, **params})


def host_controller(ros, **params):
    """The controller node in the test process (ros.probe spins it)."""
    from gso_controller.controller_node import HomeokineticNode
    return ros.host(("homeokinetic", HomeokineticNode, {**BASE, **params}))


def test_controller_answers_every_sensor_message_in_lockstep_with_its_stamp(ros):
    host_controller(ros)
    answers = ToyPlant(ros).run(300)
    assert len(answers) >= 300
    assert [s for s, _ in answers[:300]] == [k * PERIOD for k in range(300)]
    assert all(y.shape == (2,) and np.all(np.abs(y) <= 1) for _, y in answers)


def test_gamma_is_set_at_run_time_and_invalid_values_are_refused_with_reason(ros):
    host_controller(ros)
    ToyPlant(ros).run(20)
    res = ros.probe.set_parameter("homeokinetic", "gamma", 0.05)
    assert res.successful
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.05
    res = ros.probe.set_parameter("homeokinetic", "gamma", -1.0)
    assert not res.successful and res.reason
    res = ros.probe.set_parameter("homeokinetic", "gamma", "strong")
    assert not res.successful
    res = ros.probe.set_parameter("homeokinetic", "eps_c", float("nan"))
    assert not res.successful and "nan" in res.reason
    res = ros.probe.set_parameter("homeokinetic", "extended_model", False)
    assert not res.successful
    assert ros.probe.get_parameter("homeokinetic", "gamma") == 0.05


def teaching_error(ros, gamma):
    host_controller(ros, gamma=gamma, wait_for_teaching=True)
    plant = ToyPlant(ros, teach=lambda k: np.full(2, 0.6 * np.sin(2 * np.pi * k / 200)))
    answers = plant.run(3000)
    assert len(answers) >= 3000
    ys = np.array([y for _, y in answers[1500:3000]])
    targets = np.array([plant.targets[k] for k in range(1500, 3000)])
    return float(np.mean(np.sum((targets - ys) ** 2, axis=1)))


def test_motor_teaching_at_positive_gamma_lowers_the_teaching_error(ros):
    """(Lock-step: the numbers do not depend on the machine's load. A step answered late
    is sent again, its teaching too: the targets are kept per step, or they would shift
    against the answers.)"""
    free = teaching_error(ros, 0.0)
    from rosproc import fresh_domain
    ros.domain = fresh_domain()  # (host() replaces the probe and its controller)
    taught = teaching_error(ros, 0.1)
    assert taught < 0.5 * free, (free, taught)


def test_bad_sensor_and_teaching_messages_are_dropped_counted_and_state_kept(ros):
    host_controller(ros)
    plant = ToyPlant(ros)
    plant.run(50)
    c_msgs, diags = [], []
    ros.probe.node.create_subscription(Float64MultiArray, "/homeokinetic/C", c_msgs.append,
                                       contract.MONITOR_QOS)
    ros.probe.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    plant.run(55)
    assert ros.probe.spin_until(lambda: c_msgs, 5)
    ros.probe.spin_for(1.0)  # drain what is still queued
    c_before = list(c_msgs[-1].data)
    n_before = len(c_msgs)
    stamp = plant.k * PERIOD
    for bad in ([float("nan"), 0.0], [0.0, 0.0, 0.0], [], [float("inf"), 1.0]):
        plant.pub.publish(contract.vector_msg(bad, [], stamp))
    # (an empty teaching message is not garbage: it says "nothing to teach at this step")
    for bad in ([float("nan"), 0.0], [0.0, 0.0, 0.0], [1.0], [float("inf"), 1.0]):
        plant.pub_teach.publish(contract.vector_msg(bad, [], stamp))
    ros.probe.spin_for(1.0)
    assert len(c_msgs) == n_before  # no step was taken on garbage
    assert list(c_msgs[-1].data) == c_before

    def counted():
        v = diagnostics(diags)
        return v and v["rejected_sensor_messages"] == "4" and \
            v["rejected_teaching_messages"] == "4"
    assert ros.probe.spin_until(counted, 5), diagnostics(diags)
    assert len(plant.run(70)) >= 70  # and it goes on


class Feed:
    """Publishes a reading (and optionally a teaching) every 10 ms with increasing
    stamps until a condition holds, bounded in wall time."""

    def __init__(self, ros):
        self.ros, self.k = ros, 0
        qos = contract.stream_qos("realtime")
        self.sensors = ros.probe.node.create_publisher(JointState, "sensors", qos)
        self.teach = ros.probe.node.create_publisher(JointState, contract.MOTOR_TARGET,
                                                     contract.TEACHING_QOS)

    def until(self, condition, x, target=None, timeout=10.0) -> bool:
        end = time.monotonic() + timeout
        while time.monotonic() < end:
            if target is not None:
                self.teach.publish(contract.vector_msg(target, [], self.k * PERIOD))
            self.sensors.publish(contract.vector_msg(x, [], self.k * PERIOD))
            self.k += 1
            if self.ros.probe.spin_until(condition, 0.01):
                return True
        return False


def test_stale_sensors_stop_learning_zero_the_motors_and_resume(ros):
    host_controller(ros, mode="realtime", sensor_timeout=0.3)
    node = ros.probe.node
    motors, diags = [], []
    node.create_subscription(JointState, "motors", motors.append, contract.stream_qos("realtime"))
    node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 10)
    assert ros.probe.spin_until(lambda: node.count_subscribers("sensors") > 0, 30)
    feed = Feed(ros)
    assert feed.until(lambda: motors and np.any(np.abs(motors[-1].position) > 0), [0.5, -0.5])
    # the sensors stop: zero motors and "stale", within sensor_timeout plus slack
    assert ros.probe.spin_until(lambda: np.all(np.array(motors[-1].position) == 0.0)
                                and diagnostics(diags).get("stale") == "True", 10)
    n = len(motors)
    assert feed.until(lambda: len(motors) > n and np.any(np.abs(motors[-1].position) > 0)
                      and diagnostics(diags).get("stale") == "False", [0.5, -0.5])


def test_teaching_from_a_dead_teacher_stops_being_applied_after_its_timeout(ros):
    host_controller(ros, mode="realtime", teaching_timeout=0.3, gamma=0.1)
    node = ros.probe.node
    guidance = []
    node.create_subscription(String, "/homeokinetic/guidance", guidance.append,
                             contract.LATCHED_QOS)
    assert ros.probe.spin_until(lambda: node.count_subscribers("sensors") > 0, 30)
    feed = Feed(ros)
    x, target = [0.1, 0.1], [0.5, 0.5]
    assert feed.until(lambda: guidance and guidance[-1].data.startswith("motor"), x, target)
    # the teacher is dead, sensors go on: not applied once older than teaching_timeout
    assert feed.until(lambda: guidance[-1].data.startswith("none"), x), \
        [g.data for g in guidance]
    assert feed.until(lambda: guidance[-1].data.startswith("motor"), x, target)  # back


def load_state(path):
    with np.load(path) as d:
        return d["state"].copy()


def test_killed_controller_restarts_from_its_state_file(ros):
    state = ros.tmp / "learned.npz"
    ctl = start_controller(ros, state_file=str(state), save_period=0.0)
    ToyPlant(ros).run(400)
    res = ros.probe.call(Trigger, "/homeokinetic/save", Trigger.Request())
    assert res.success, res.message
    saved = load_state(state)
    ctl.kill()  # SIGKILL: no shutdown save
    assert np.array_equal(load_state(state), saved)
    again = start_controller(ros, state_file=str(state), save_period=0.0)
    assert ros.probe.spin_until(lambda: "loaded learned state" in again.output(), 30)
    again.stop()  # SIGINT: the shutdown save writes what it holds, unchanged
    assert "shutdown: saved" in again.output()
    assert np.array_equal(load_state(state), saved)


def test_damaged_state_file_of_ours_is_kept_as_corrupt_1_and_the_controller_starts_fresh(ros):
    state = ros.tmp / "learned.npz"
    ctl = start_controller(ros, state_file=str(state), save_period=0.0)
    ToyPlant(ros).run(50)
    assert ros.probe.call(Trigger, "/homeokinetic/save", Trigger.Request()).success
    ctl.kill()
    whole = state.read_bytes()
    state.write_bytes(whole[: len(whole) // 2])  # truncated (BadZipFile)
    proc = start_controller(ros, state_file=str(state), save_period=0.0)
    assert ros.probe.spin_until(lambda: "kept as" in proc.output(), 30), proc.output()
    assert (ros.tmp / "learned.npz.corrupt.1").read_bytes() == whole[: len(whole) // 2]
    assert len(ToyPlant(ros).run(30)) >= 30  # running, fresh


def test_monitor_every_thins_the_monitoring_topics_not_the_control(ros):
    host_controller(ros, monitor_every=10)
    c_msgs = []
    ros.probe.node.create_subscription(Float64MultiArray, "/homeokinetic/C", c_msgs.append,
                                       contract.MONITOR_QOS)
    assert len(ToyPlant(ros).run(200)) >= 200  # every step answered
    ros.probe.spin_for(1.0)
    assert 15 <= len(c_msgs) <= 20, len(c_msgs)  # one in ten of the ~200 steps
