"""The teacher node, in-process (the node and a probe on one private Context, real DDS
between them): what each kind answers, with which stamp, and what it refuses. The
process side (exit codes, signals) is the same `node_main.run` every node has, tested
with the controller (test_controller_node.py, test_faults.py)."""
from __future__ import annotations

import numpy as np
import pytest
from diagnostic_msgs.msg import DiagnosticArray
from nav_msgs.msg import Odometry
from rosproc import Probe, diagnostics, format_value, fresh_domain
from sensor_msgs.msg import JointState

import gso_msgs_py as contract
from gso_msgs_py.node_params import NothingToRun, StartupError

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

MS = 1_000_000


class TeacherRig:
    """A teacher node of `params` and a probe that feeds its inputs and keeps its output."""

    def __init__(self, params: dict, out_topic: str, inputs: dict):
        from gso_controller.teacher_nodes import TeacherNode
        args = [a for k, v in params.items() for a in ("-p", f"{k}:={format_value(v)}")]
        self.probe = Probe(fresh_domain(), ros_args=args)
        self.node = self.probe.host(lambda ctx: TeacherNode(context=ctx))
        mode = params.get("mode", "realtime")
        self.pubs = {topic: self.probe.node.create_publisher(kind, topic,
                                                             contract.stream_qos(mode))
                     for topic, kind in inputs.items()}
        self.got = []
        self.probe.node.create_subscription(JointState, out_topic, self.got.append,
                                            contract.TEACHING_QOS)
        self.diags = []
        self.probe.node.create_subscription(DiagnosticArray, "/diagnostics", self.diags.append,
                                            10)
        assert self.probe.spin_until(lambda: all(
            self.probe.node.count_subscribers(t) > 0 for t in inputs) and
            self.probe.node.count_publishers(out_topic) > 0, 20)
        self.probe.spin_for(0.3)

    def send(self, topic: str, values, stamp_ns: int) -> None:
        self.pubs[topic].publish(contract.vector_msg(values, [], stamp_ns))

    def first(self, topic: str, msg, what=lambda got: got) -> None:
        """Publish until the teacher answers (the first messages can be lost to discovery)."""
        assert self.probe.publish_until(self.pubs[topic], msg, lambda: what(self.got))

    def answers(self) -> list[tuple[int, list[float]]]:
        return [(contract.stamp_ns(m.header.stamp), list(m.position)) for m in self.got]

    def settle(self, count: int, timeout: float = 5.0) -> list[tuple[int, list[float]]]:
        self.probe.spin_until(lambda: len(self.got) >= count, timeout)
        self.probe.spin_for(0.2)  # (and nothing more arrives)
        return self.answers()


@pytest.fixture
def rigs():
    made = []
    yield lambda *a: made.append(TeacherRig(*a)) or made[-1]
    for r in made:
        r.probe.close()


def test_the_motor_teacher_answers_each_reading_with_the_pattern_at_its_time(rigs):
    r = rigs({"kind": "motor_teacher", "pattern": "square", "amplitude": 0.5, "period": 1.0,
              "n_motors": 2}, contract.MOTOR_TARGET, {"sensors": JointState})
    r.first("sensors", contract.vector_msg([0.0] * 3, [], 250 * MS))
    r.send("sensors", [0.0] * 3, 750 * MS)
    assert dict(r.settle(2)) == {250 * MS: [0.5, 0.5], 750 * MS: [-0.5, -0.5]}


def test_the_sensor_teacher_fixes_component_one_and_keeps_the_others(rigs):
    r = rigs({"kind": "sensor_teacher", "rule": ["0", "keep", "keep"]}, contract.SENSOR_TARGET,
             {"sensors": JointState})
    r.first("sensors", contract.vector_msg([0.3, -0.2, 0.9], [], 70 * MS))
    assert r.answers()[0] == (70 * MS, [0.0, -0.2, 0.9])


def test_the_reward_teacher_rewards_speed_and_refuses_an_unknown_reward(rigs):
    r = rigs({"kind": "reward_teacher", "reward": "speed", "scale": 2.0}, contract.REWARD,
             {"odom": Odometry})
    odom = Odometry()
    odom.header.stamp.sec = 3
    odom.pose.pose.orientation.w = 1.0
    odom.twist.twist.linear.x, odom.twist.twist.linear.y = 3.0, 4.0
    r.first("odom", odom)
    assert r.answers()[0] == (3_000_000_000, [2.0 * np.tanh(5.0 / 4.0 - 1.0)])  # 2007
    res = r.probe.set_parameter("teacher", "reward", "happiness")
    assert not res.successful and "one of" in res.reason
    assert r.node.teacher.reward.kind == "speed"


def test_kind_none_has_nothing_to_run_and_an_unknown_kind_is_refused():
    from gso_controller.teacher_nodes import TeacherNode
    for params, error, text in ((["-p", "kind:=none"], NothingToRun, "nothing to teach"),
                                ([], NothingToRun, "nothing to teach"),
                                (["-p", "kind:=oracle"], StartupError, "kind must be none or"),
                                (["-p", "kind:=motor_teacher", "-p", "rule:=[a]"],
                                 StartupError, "unknown parameter 'rule'")):
        probe = Probe(fresh_domain(), ros_args=params)
        try:
            with pytest.raises(error, match=text):
                TeacherNode(context=probe.context)
            if error is NothingToRun:  # (it ends: its node is gone from the graph)
                probe.spin_for(0.3)
                assert "teacher" not in probe.node.get_node_names()
        finally:
            probe.close()


# --- cross-motor: y(t-1) for step t, paired by the sensor stream's stamps ------------------

def cross_motor(rigs, mode="lockstep", **params):
    return rigs({"kind": "cross_motor_teacher", "mode": mode, **params},
                contract.MOTOR_TARGET, {"sensors": JointState, "motors": JointState})


def test_lockstep_pairs_the_answer_to_a_reading_with_the_next_reading_whatever_the_period(rigs):
    r = cross_motor(rigs, signs=[1.0, -1.0])
    r.first("sensors", contract.vector_msg([0.0, 0.0], [], 0))  # the first step
    assert r.answers() == [(0, [])]  # nothing to teach: no y(t-1)
    r.send("motors", [0.3, 0.7], 0)  # y(0) before x(1) ...
    r.probe.spin_for(0.2)
    r.send("sensors", [0.0, 0.0], 17 * MS)  # (not a 10 ms period: no period is assumed)
    r.send("sensors", [0.0, 0.0], 40 * MS)  # ... x(2) before y(1)
    r.probe.spin_for(0.2)
    r.send("motors", [0.1, -0.4], 17 * MS)
    assert r.settle(3) == [(0, []), (17 * MS, [0.7, -0.3]), (40 * MS, [-0.4, -0.1])]


def test_lockstep_a_repeated_reading_is_answered_once_and_a_reset_starts_over(rigs):
    r = cross_motor(rigs)
    r.first("sensors", contract.vector_msg([0.0, 0.0], [], 0))
    r.send("motors", [0.3, 0.7], 0)
    r.probe.spin_for(0.2)
    r.send("sensors", [0.0, 0.0], 10 * MS)
    r.send("sensors", [0.0, 0.0], 10 * MS)  # the bridge asks again (its answer was lost)
    r.probe.spin_for(0.3)
    r.send("sensors", [0.0, 0.0], 0)  # time went back: the bridge was reset
    assert r.settle(3) == [(0, []), (10 * MS, [0.7, 0.3]), (0, [])]


def test_realtime_answers_each_output_at_once_stamped_with_the_newest_reading(rigs):
    r = cross_motor(rigs, mode="realtime")
    r.first("sensors", contract.vector_msg([0.0, 0.0], [], 5 * MS))
    r.send("sensors", [0.0, 0.0], 15 * MS)
    r.probe.spin_for(0.2)
    r.first("motors", contract.vector_msg([0.3, 0.7], [], 5 * MS), lambda got: len(got) > 1)
    assert r.answers()[1] == (15 * MS, [0.7, 0.3])


def test_a_bad_output_teaches_nothing_and_is_counted(rigs):
    r = cross_motor(rigs)
    r.first("sensors", contract.vector_msg([0.0, 0.0], [], 0))
    r.send("motors", [float("nan"), 0.7], 0)
    r.send("sensors", [0.0, 0.0], 10 * MS)
    assert r.probe.spin_until(
        lambda: diagnostics(r.diags, "teacher").get("rejected_messages") == "1", 5)
    assert r.answers() == [(0, [])]  # nothing taught from garbage
