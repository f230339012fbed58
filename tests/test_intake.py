"""The controller node's input decisions without ROS (gso_controller/intake.py): the
stamp policy, the realtime choice among waiting readings, the teaching board and the
lock-step join. The node tests (test_controller_intake.py, test_lab_faults.py,
test_equivalence.py) show the node uses them; these pin the rules down one by one."""
from __future__ import annotations

import numpy as np
import pytest

from gso_controller.intake import LockstepJoin, Refused, StampPolicy, Teaching, TeachingBoard

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

S = 1_000_000_000


class Log:
    def __init__(self):
        self.lines = []

    def info(self, text):
        self.lines.append(("info", text))

    def warning(self, text):
        self.lines.append(("warning", text))


def counters():
    return dict.fromkeys(("old_stamps", "clock_resets", "duplicate_sensor_messages",
                          "contested_readings",
                          "superseded_sensor_messages", "teaching_timeouts"), 0)


def policy(mode="realtime"):
    board = TeachingBoard()
    c, log = counters(), Log()
    return StampPolicy(mode, 0.5, c, log, on_reset=board.clear), board, c, log


X = np.zeros(2)


def test_realtime_old_readings_are_refused_unless_the_clock_went_back():
    p, board, c, log = policy()
    p.admit(X, 5 * S, now=5 * S)
    p.last_stamp = 5 * S  # stepped on
    with pytest.raises(Refused, match="older than the last one used") as err:
        p.admit(X, 4 * S, now=6 * S)
    assert err.value.counter is None and c["old_stamps"] == 1
    board.put(Teaching("reward", 1.0, 5 * S, 0.0))
    p.admit(X, 1 * S, now=1 * S)  # the clock went back too: a reset
    assert c["clock_resets"] == 1 and p.reset_pending and p.last_stamp == -1
    assert not board.by_kind, "what waited for the old episode is dropped"


def test_lockstep_a_lower_stamp_is_the_bridges_reset_and_ahead_is_refused():
    p, _, c, _ = policy("lockstep")
    p.last_stamp = 9 * S
    p.admit(X, 0, now=0)
    assert c["clock_resets"] == 1 and p.reset_pending
    with pytest.raises(Refused, match="ahead of the clock"):
        p.admit(X, 2 * S, now=1 * S)  # more than 0.5 s ahead


def test_an_unstamped_robot_gets_arrival_times_from_its_second_reading_said_once():
    p, _, c, log = policy()
    assert p.admit(X, 0, now=3 * S)[1] == 0  # the first may be a simulation's time 0
    p.last_stamp = 0
    assert p.admit(X, 0, now=4 * S)[1] == 4 * S
    assert p.admit(X, 0, now=5 * S)[1] == 5 * S
    assert [t for k, t in log.lines if k == "warning"] == [
        "sensor messages carry no stamp (0): their arrival time is used instead"]


def test_the_newest_reading_is_chosen_older_ones_never_read_the_first_of_a_stamp_wins():
    p, _, c, _ = policy()
    read = []

    def reader(msg):
        read.append(msg)
        return msg
    waiting = [(np.array([0.0]), 1), (np.array([0.1]), 2), (np.array([0.9]), 2)]
    chosen = p.choose(waiting, reader)
    assert chosen[0][0] == 0.1, "of two readings stamped 2 the first received is used"
    assert c["duplicate_sensor_messages"] == 1 and c["superseded_sensor_messages"] == 1
    assert read == waiting[::-1], "reading 1 was read to see it is older, nothing before it"
    p.current, p.last_stamp = chosen, 2
    assert p.choose([(np.array([0.5]), 2)], reader) is None  # never stepped on twice
    assert not p.fresh()


def test_teaching_applies_by_age_in_real_time_and_by_stamp_in_lockstep():
    board = TeachingBoard()
    board.put(Teaching("motor_target", np.ones(2), 7, wall=10.0))
    board.put(Teaching("reward", None, 8, wall=10.0))  # "nothing to teach at this step"
    assert [t.kind for t in board.for_step(8, 10.2, by_stamp=False, timeout=0.5)] == [
        "motor_target"]
    assert board.for_step(8, 11.0, by_stamp=False, timeout=0.5) == []  # too old
    assert [t.kind for t in board.for_step(7, 99.0, by_stamp=True, timeout=0.5)] == [
        "motor_target"]
    assert board.for_step(8, 10.0, by_stamp=True, timeout=0.5) == []


def test_the_lockstep_join_waits_bounded_from_first_sight_then_steps_without_waiting_again():
    board, c, log = TeachingBoard(), counters(), Log()
    join = LockstepJoin(board, c, log)
    reading = (X, 3 * S)
    assert join.decide(reading, -1, 0.0, True, wait=5.0) is None  # not seen yet
    join.seen(3 * S, wall=100.0)
    assert join.decide(reading, -1, 104.0, True, wait=5.0) == "wait"
    join.seen(3 * S, wall=104.5)  # re-published: the wait still counts from 100
    assert join.decide(reading, -1, 105.1, True, wait=5.0) == "step"
    assert c["teaching_timeouts"] == 1 and board.teacher_absent
    join.seen(4 * S, wall=106.0)
    assert join.decide((X, 4 * S), 3 * S, 106.0, True, wait=5.0) == "step"  # no new wait
    board.put(Teaching("reward", 0.5, 5 * S, wall=107.0))  # the teacher is back
    join.seen(6 * S, wall=107.0)
    assert join.decide((X, 6 * S), 4 * S, 107.0, True, wait=5.0) == "wait"
    board.put(Teaching("reward", 0.5, 6 * S, wall=107.1))
    assert join.decide((X, 6 * S), 4 * S, 107.1, True, wait=5.0) == "step"
    join.seen(6 * S, wall=107.2)  # answered already: answer again, never step twice
    assert join.decide((X, 6 * S), 6 * S, 107.2, True, wait=5.0) == "again"
    assert c["duplicate_sensor_messages"] == 1


def test_the_direct_cdr_reader_agrees_with_deserialize_and_never_crashes():
    """contract._cdr_positions (a flood of bad readings is read at its rate: 3 us against
    deserialize_message's 12-17 us) gives what deserialize_message gives, for any header,
    names and fields; cut or damaged bytes are None or values, never an exception."""
    import numpy as np
    from rclpy.serialization import deserialize_message, serialize_message
    from sensor_msgs.msg import JointState

    import gso_msgs_py as contract
    from gso_msgs_py.contract import _cdr_positions
    rng = np.random.default_rng(0)
    for _ in range(3000):
        m = JointState()
        m.header.stamp.sec = int(rng.integers(0, 2**31 - 1))
        m.header.stamp.nanosec = int(rng.integers(0, 10**9))
        m.header.frame_id = "f" * int(rng.integers(0, 9))
        m.name = ["j" * int(rng.integers(0, 7)) for _ in range(int(rng.integers(0, 5)))]
        m.position = rng.standard_normal(int(rng.integers(0, 7))).tolist()
        m.velocity = rng.standard_normal(int(rng.integers(0, 3))).tolist()
        data = serialize_message(m)
        values, stamp = _cdr_positions(data)
        ref = deserialize_message(data, JointState)
        assert np.array_equal(values, np.array(ref.position))
        assert stamp == contract.stamp_ns(ref.header.stamp)
        cut = data[:int(rng.integers(0, len(data)))]
        junk = bytearray(data)
        junk[int(rng.integers(0, len(data)))] = int(rng.integers(0, 256))
        for damaged in (bytes(cut), bytes(junk)):
            got = _cdr_positions(damaged)
            assert got is None or got[0].dtype == np.float64


def test_a_robot_whose_time_starts_again_is_taken_as_restarted_after_a_run_of_readings():
    """(After the robot's clock jumped back, every reading was refused as old until the
    node's clock caught up - for ever, with a robot that restarts at 0.) A few late
    copies are refused; RESTART_RUN distinct readings in a row behind: its restart."""
    from gso_controller.intake import RESTART_RUN
    p, board, c, log = policy()
    p.admit(X, 100 * S, now=100 * S)
    p.last_stamp = 100 * S  # stepped on
    for k in range(3):  # late copies of older readings, then the robot goes on
        with pytest.raises(Refused):
            p.admit(X, (99 - k) * S, now=100 * S)
    p.admit(X, 101 * S, now=101 * S)
    p.last_stamp = 101 * S
    assert c["old_stamps"] == 3 and c["clock_resets"] == 0
    for k in range(1, RESTART_RUN):  # the robot restarted: its time from 0 again
        with pytest.raises(Refused):
            p.admit(X, k * S // 100, now=102 * S)
    assert c["clock_resets"] == 0
    assert p.admit(X, RESTART_RUN * S // 100, now=102 * S)[1] == RESTART_RUN * S // 100
    assert c["clock_resets"] == 1 and p.reset_pending and p.last_stamp == -1
    assert sum("taken as its restart" in text for _, text in log.lines) == 1
