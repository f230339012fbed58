"""What the controller node takes in, decided without ROS: which sensor reading a step
uses (the stamp policy), which teaching applies to a step, and when a lock-step answer is
due. The node parses messages, calls these and publishes; they never see a message.

Stamps are ns of the node's clock; walls are time.monotonic() seconds; both are passed in,
so the objects are tested without DDS (tests/test_intake.py). `counters` is the node's
dict (what /diagnostics reports), `log` anything with info() and warning().
"""
from __future__ import annotations

import dataclasses

import numpy as np

from gso_msgs_py.spec import NS_PER_S

Reading = tuple[np.ndarray, int]  # (x, stamp ns)
# Real time: this many distinct readings in a row stamped before the last one used are the
# robot's time started again (a restart), not late copies: taken as a reset. Fewer are
# refused as old (ROS's clock-jump callbacks are the node clock's, not the robot's).
RESTART_RUN = 20
CONTEST_HOLD = 100  # steps without learning after two readings of one stamp disagreed


@dataclasses.dataclass
class Teaching:
    kind: str  # what the teacher produces: teachers.PRODUCES
    value: object  # np.ndarray or float; None: "nothing to teach at this step"
    stamp: int  # ns, the step it is meant for
    wall: float  # monotonic time of receipt


class Refused(Exception):
    """A reading not to use: `reason` for /diagnostics, `counter` to count it in (None: the
    caller's own)."""

    def __init__(self, reason: str, counter: str | None = "rejected_sensor_messages"):
        super().__init__(reason)
        self.reason, self.counter = reason, counter


class StampPolicy:
    """The sensor stream's stamps. Real time: a reading older than the last one used is
    refused unless the clock went back too; more than `tolerance_s` ahead of the clock is
    refused; a robot that never stamps (always 0) is stepped on arrival time; RESTART_RUN
    distinct readings in a row behind the last one used are the robot's restart. Lock-step: a
    lower stamp is the bridge's reset. A reset is documented: counted, the next step acts
    without learning, `on_reset()` drops what was waiting for the old episode."""

    def __init__(self, mode: str, tolerance_s: float, counters: dict, log, on_reset):
        self.mode, self.counters, self.log, self.on_reset = mode, counters, log, on_reset
        self.tolerance_s = tolerance_s
        self.last_stamp = -1  # of the reading last stepped on
        self.current: Reading | None = None  # the newest usable reading
        self.reset_pending = False
        self.unstamped = False  # said once
        self.last_rejection = ""
        self._behind: set[int] = set()  # distinct stamps refused as old since the last use
        self.hold = 0  # steps left without learning: readings contested (see _compare)

    def admit(self, x: np.ndarray, stamp: int, now: int) -> Reading:
        """The reading (x, stamp) as a step may use it, or Refused."""
        if stamp == 0 and now > 0 and self.mode == "realtime" and (
                self.unstamped or self.last_stamp == 0):
            # a second reading stamped 0: an unstamped robot (many hobby drivers), its
            # arrival time stands in (the first may be a simulation's time 0)
            if not self.unstamped:
                self.unstamped = True
                self.log.warning("sensor messages carry no stamp (0): their arrival time is "
                                 "used instead")
            stamp = now
        if now > 0 and stamp > now + round(self.tolerance_s * NS_PER_S):
            raise Refused(f"sensor message stamped {stamp / 1e9:.3f} s, ahead of the clock "
                          f"({now / 1e9:.3f} s)")
        if stamp < self.last_stamp:
            # realtime: an old reading unless the clock went back too. Lock-step: the bridge
            # is the only source of readings and a lower stamp is its reset or restart
            if self.mode == "realtime" and now >= self.last_stamp:
                self._behind.add(stamp)
                if len(self._behind) < RESTART_RUN:
                    self.counters["old_stamps"] += 1
                    raise Refused(f"sensor message stamped {stamp / 1e9:.3f} s, older than "
                                  f"the last one used ({self.last_stamp / 1e9:.3f} s)",
                                  counter=None)
                # RESTART_RUN distinct readings in a row behind the last one used: not a
                # few late copies but the robot's own time started again (its restart)
                self.log.info(f"{RESTART_RUN} readings in a row stamped before the last one "
                              f"used ({self.last_stamp / 1e9:.3f} s): the robot's time "
                              f"started again at {stamp / 1e9:.3f} s, taken as its restart")
            self.counters["clock_resets"] += 1  # a new episode, not a transition to learn
            self.log.info(f"time went back to {stamp / 1e9:.3f} s: reset, the next step does "
                          "not learn")
            self.last_stamp = -1
            self.reset_pending = True
            self.on_reset()
        self._behind.clear()
        return x, stamp

    def duplicate(self, stamp: int) -> None:
        self.counters["duplicate_sensor_messages"] += 1
        self.last_rejection = (f"a second reading stamped {stamp / 1e9:.3f} s (the first one "
                               "is used)")

    def choose(self, waiting: list, read) -> Reading | None:
        """Real time: of the messages waiting (oldest first), the reading to use, checked
        from the newest back (`read(message)`: a Reading, or None when refused) until a
        usable one is found; older ones are superseded, never read. Of readings with one
        stamp the first received wins (a copy with other values must not replace the
        robot's reading); the one already stepped on is never used twice."""
        chosen, chosen_i = None, len(waiting)
        for i in range(len(waiting) - 1, -1, -1):
            reading = read(waiting[i])
            if reading is None:
                continue
            if reading[1] == self.last_stamp:
                self.duplicate(reading[1])
                if self.current is not None and self.current[1] == reading[1]:
                    self._compare(self.current[0], reading[0], reading[1])
                if chosen is None:
                    continue
                break
            if chosen is None:
                if self.current is None or reading[1] >= self.current[1] or self.reset_pending:
                    chosen, chosen_i = reading, i
                continue
            if reading[1] != chosen[1]:
                break  # older: superseded
            self.duplicate(chosen[1])  # the same stamp received earlier: that one wins
            self._compare(chosen[0], reading[0], chosen[1])
            chosen, chosen_i = reading, i
        if chosen is not None:
            self.counters["superseded_sensor_messages"] += chosen_i
        return chosen

    def _compare(self, a: np.ndarray, b: np.ndarray, stamp: int) -> None:
        """Two readings of one stamp with other values: someone else publishes on the
        robot's topic (an impostor, a second robot). Which is the robot's cannot be told
        (rclpy gives no publisher identity), so nothing is learned for CONTEST_HOLD steps
        after the last such pair; the controller acts on the first received meanwhile.
        (The node learns on when the topic has one publisher: a robot whose stamps repeat.)"""
        if np.array_equal(a, b):
            return  # (a copy: harmless)
        self.counters["contested_readings"] += 1
        if self.hold == 0:
            self.log.warning(f"two readings stamped {stamp / 1e9:.3f} s with other values: "
                             f"another publisher on the sensor topic? while there is one, "
                             f"no learning until {CONTEST_HOLD} steps pass without such a "
                             "pair")
        self.hold = CONTEST_HOLD

    def learns(self) -> bool:
        """May the step about to be taken learn? (Not while readings are contested; each
        call is one step.)"""
        if self.hold:
            self.hold -= 1
            return False
        return True

    def fresh(self) -> bool:
        """A usable reading not yet stepped on?"""
        return self.current is not None and self.current[1] != self.last_stamp


class TeachingBoard:
    """The newest teaching of each kind, and which of it applies to a step. Real time:
    what arrived within `timeout` s. Lock-step with waiting: only what is stamped for the
    step. A value None is "nothing to teach at this step"."""

    def __init__(self):
        self.by_kind: dict[str, Teaching] = {}
        self.teacher_absent = False  # a lock-step wait expired: do not wait again until
        # the teacher publishes

    def put(self, teaching: Teaching) -> None:
        self.by_kind[teaching.kind] = teaching
        self.teacher_absent = False

    def clear(self) -> None:
        self.by_kind.clear()

    def has(self, stamp: int) -> bool:
        return any(t.stamp == stamp for t in self.by_kind.values())

    def for_step(self, stamp: int, wall: float, by_stamp: bool, timeout: float) -> list:
        return [t for t in self.by_kind.values() if t.value is not None and (
            t.stamp == stamp if by_stamp else wall - t.wall <= timeout)]


class LockstepJoin:
    """When the answer to a lock-step reading is due: at once, or once its teaching has
    come (waiting at most `wait` s, counted from the first time that step was seen,
    whatever the bridge re-publishes); a reading already answered is answered again
    (its answer was lost) without a second step."""

    def __init__(self, board: TeachingBoard, counters: dict, log):
        self.board, self.counters, self.log = board, counters, log
        self.pending: tuple[int, float] | None = None  # (stamp, first seen wall)

    def seen(self, stamp: int, wall: float) -> None:
        if self.pending is None or self.pending[0] != stamp:
            self.pending = (stamp, wall)  # a re-publication keeps the first time

    def decide(self, reading: Reading | None, last_stamp: int, wall: float,
               needs_teaching: bool, wait: float) -> str | None:
        """None (nothing to do), "again" (answer the last answer again), "wait", "step"."""
        if reading is None or self.pending is None:
            return None
        stamp = reading[1]
        if stamp == last_stamp:
            self.counters["duplicate_sensor_messages"] += 1
            self.pending = None
            return "again"
        if needs_teaching and not self.board.teacher_absent and not self.board.has(stamp):
            if wall - self.pending[1] < wait:
                return "wait"
            self.board.teacher_absent = True
            self.counters["teaching_timeouts"] += 1
            self.log.warning(f"no teaching for step {stamp / 1e9:.2f} s within {wait} s: "
                             "stepping without it, and not waiting again until the teacher "
                             "is back")
        self.pending = None
        return "step"
