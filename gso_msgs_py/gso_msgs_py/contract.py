"""The interface contract of the GSO node stack: topic names, QoS, message <->
numpy conversion, stamp rules. Every node imports its names from here.

Topics (relative, so a namespace or remap moves a whole robot):

| topic | type | who publishes |
|---|---|---|
| `sensors` | sensor_msgs/JointState (name = sensor names, position = values) | sim_bridge |
| `odom` | nav_msgs/Odometry (ground truth of the robot body) | sim_bridge |
| `/clock` | rosgraph_msgs/Clock | sim_bridge |
| `motors` | sensor_msgs/JointState (name = motor names, position = y) | homeokinetic |
| `teaching/motor_target` | JointState, y_G | motor_teacher, cross_motor_teacher |
| `teaching/sensor_target` | JointState, x_G | sensor_teacher |
| `teaching/reward` | JointState, one entry `reward` | reward_teacher |
| `homeokinetic/errors` etc. | monitoring, see the controller node | homeokinetic |

Stamp rules: `sensors` and `odom` carry the sim time of the state. A `motors`
message carries the stamp of the `sensors` message it answers. A teaching
message carries the stamp of the sensor reading it is meant for (the step at
which the controller consumes it); in lock-step the controller waits for it.
A teaching message with no values says "nothing to teach at this step" (e.g.
the cross-motor teacher at the first step, where no previous output exists):
the controller stops waiting for that step and learns without teaching.
"""

from __future__ import annotations

import math
import struct
import time
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from rclpy.callback_groups import CallbackGroup
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
    qos_profile_sensor_data,
)
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from .spec import JOINT_FIELDS, MODES, NS_PER_S  # noqa: F401  (names of the contract)

SENSORS = "sensors"
MOTORS = "motors"
ODOM = "odom"
CLOCK = "/clock"
MOTOR_TARGET = "teaching/motor_target"
SENSOR_TARGET = "teaching/sensor_target"
REWARD = "teaching/reward"


def keep_last(depth: int, reliable: bool = True, latched: bool = False) -> QoSProfile:
    return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=depth,
                      reliability=ReliabilityPolicy.RELIABLE if reliable
                      else ReliabilityPolicy.BEST_EFFORT,
                      durability=DurabilityPolicy.TRANSIENT_LOCAL if latched
                      else DurabilityPolicy.VOLATILE)


# lock-step must not lose a message; real time wants the newest one. Depth 1000: a
# reliable reader (recorder, monitor) of a lock-step stream at ~1 kHz that stalls for
# up to a second (a busy 2-core machine) must not have unacknowledged samples
# overwritten in the writer's history (KEEP_LAST drops them, reliable or not).
RELIABLE = keep_last(1000)
# teaching is answered per step and consumed at once: a shallow reliable queue, so a
# flood of (large) teaching messages cannot pile up in the reader's history
TEACHING_QOS = keep_last(10)
MONITOR_QOS = RELIABLE
# the nodes' services (~/step, ~/pause, ~/reset, ~/save): rclpy's default request queue
# is 10 deep, and of 20 calls in flight the rest waited for the caller's retry (a paused
# bridge answered ~8 ~/step calls a second); a queue as deep as the streams'
SERVICE_QOS = keep_last(1000)
# state that changes rarely (e.g. which guidance is active): late joiners get the last value
LATCHED_QOS = keep_last(1, latched=True)
# the controller's own reader of `sensors` in real time: best effort like the stream, but
# deep enough that a flood of other messages between two control ticks (10 000/s: ~100
# per tick) cannot push the robot's newest reading out before the tick takes it
SENSOR_READER_QOS = keep_last(200, reliable=False)


def stream_qos(mode: str) -> QoSProfile:
    """QoS of the sensor and motor streams: sensor-data (best effort, shallow)
    in real time, reliable in lock-step."""
    if mode not in MODES:
        raise ValueError(f"mode must be one of {MODES}, got {mode!r}")
    return RELIABLE if mode == "lockstep" else qos_profile_sensor_data


def time_from_ns(ns: int) -> Time:
    return Time(sec=int(ns // NS_PER_S), nanosec=int(ns % NS_PER_S))


def stamp_ns(stamp: Time) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def vector_msg(values: Sequence[float] | np.ndarray, names: Sequence[str],
               stamp_ns_: int, frame_id: str = "") -> JointState:
    """A stamped, named vector (JointState.position carries the values)."""
    msg = JointState()
    msg.header.stamp = time_from_ns(stamp_ns_)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(v) for v in values]
    return msg


class BadMessage(ValueError):
    """A message that must be dropped (and counted), with the reason."""


class SizeMismatch(BadMessage):
    """A vector of another size than expected (`got`, `expected`)."""

    def __init__(self, text: str, got: int, expected: int):
        super().__init__(text)
        self.got, self.expected = got, expected


def vector_from_msg(msg: JointState, size: int, what: str) -> np.ndarray:
    """Values of a named vector message, checked: exactly `size` finite numbers."""
    return _checked(np.array(msg.position, dtype=np.float64), size, what)


def _checked(values: np.ndarray, size: int, what: str) -> np.ndarray:
    """values if they are exactly `size` finite numbers, else SizeMismatch / BadMessage."""
    if len(values) != size:
        raise SizeMismatch(f"{what}: expected {size} values, got {len(values)}",
                           len(values), size)
    # a sum is finite if every element is (cheap); only then is the full check needed
    if not math.isfinite(float(values.sum())) and not np.all(np.isfinite(values)):
        raise BadMessage(f"{what}: non-finite values {values.tolist()}")
    return values


def scalar_from_msg(msg: JointState, what: str) -> float:
    if len(msg.position) != 1 or not math.isfinite(msg.position[0]):
        raise BadMessage(f"{what}: expected one finite value, got {list(msg.position)}")
    return float(msg.position[0])


def max_vector_bytes(size: int) -> int:
    """Largest serialized JointState accepted for a vector of `size` values (header,
    names of up to ~200 characters each, values): larger ones are rejected before
    they are converted."""
    return 1024 + 256 * max(size, 1)


def _joint_state(data: bytes, limit: int, what: str, values: str = "") -> JointState:
    """A serialized JointState, its byte length bounded before it is deserialized."""
    if len(data) > limit:
        raise BadMessage(f"{what}: {len(data)} bytes, more than {limit}{values}")
    try:
        return deserialize_message(data, JointState)
    except Exception as exc:  # malformed CDR from a foreign writer
        raise BadMessage(f"{what}: cannot deserialize ({exc})") from None


def _cdr_positions(data: bytes) -> tuple[np.ndarray, int] | None:
    """(position values, stamp ns) read straight from a little-endian CDR JointState
    (what every DDS writer here sends): 3 us a message where deserializing it is 12-17
    us - a flood of 10 000 bad readings a second is read at that rate. None when the
    bytes are not such a message as far as this reader can tell (then deserialize_message
    decides, and says what is wrong)."""
    try:
        if data[0:2] != b"\x00\x01":  # (CDR, little endian)
            return None
        sec, nsec, length = _U32X3.unpack_from(data, 4)
        o = 12 + length  # past frame_id (offsets below are from the body's start, 4)
        o = (o + 3) & ~3
        (names,) = _U32.unpack_from(data, 4 + o)
        o += 4
        for _ in range(names):  # each a length and its characters, 4-aligned
            o = (o + 3) & ~3
            (n,) = _U32.unpack_from(data, 4 + o)
            o += 4 + n
        o = (o + 3) & ~3
        (count,) = _U32.unpack_from(data, 4 + o)  # position: a count, then 8-aligned doubles
        o += 4
        if count:
            o = (o + 7) & ~7
        end = 4 + o + 8 * count
        if end > len(data) or sec < 0:
            return None
        values = np.frombuffer(data, "<f8", count, 4 + o).copy()
    except (IndexError, ValueError, struct.error):
        return None
    return values, sec * NS_PER_S + nsec


_U32, _U32X3 = struct.Struct("<I"), struct.Struct("<iII")


def vector_from_raw(data: bytes, size: int, what: str,
                    allow_empty: bool = False) -> tuple[np.ndarray, int]:
    """(values, stamp ns) of a serialized JointState of `size` values, its byte length
    bounded before it is deserialized. allow_empty: no values is accepted too."""
    limit = max_vector_bytes(size)
    fast = _cdr_positions(data) if len(data) <= limit else None
    if fast is not None:
        values, stamp = fast
        if allow_empty and len(values) == 0:
            return np.zeros(0), stamp
        return _checked(values, size, what), stamp
    msg = _joint_state(data, limit, what, f" for {size} values")
    stamp = stamp_ns(msg.header.stamp)
    if allow_empty and len(msg.position) == 0:
        return np.zeros(0), stamp
    return vector_from_msg(msg, size, what), stamp


def vector_size_from_raw(data: bytes, max_size: int, what: str) -> int:
    """How many values a serialized JointState carries (1..max_size; its byte length
    bounded before it is deserialized): to size a controller by its first reading."""
    msg = _joint_state(data, max_vector_bytes(max_size), what, f" (at most {max_size} "
                       "values)")
    size = len(msg.position)
    if not 0 < size <= max_size:
        raise BadMessage(f"{what}: {size} values; a robot's size is 1 to {max_size}")
    return size


MAX_JOINTS = 1024  # joints a JointState from a robot may carry (its byte length bound)


def joints_from_raw(data: bytes, joints: Sequence[str], field: str,
                    what: str) -> tuple[np.ndarray, int]:
    """(values of `joints` by name, stamp ns) from a serialized JointState as
    ros2_control's joint_state_broadcaster publishes it: names in any order, more joints
    than needed, one of position / velocity / effort. A joint missing, a field shorter
    than the names, or a non-finite value is a BadMessage (never a silent mix-up)."""
    msg = _joint_state(data, max_vector_bytes(MAX_JOINTS), what)
    values = getattr(msg, field)
    if len(values) != len(msg.name):
        raise BadMessage(f"{what}: {len(msg.name)} names but {len(values)} {field} values")
    index = {name: i for i, name in enumerate(msg.name)}
    if len(index) != len(msg.name):  # a name twice: which value is the joint's?
        seen: set[str] = set()
        twice = sorted({n for n in msg.name if n in seen or seen.add(n)})
        raise BadMessage(f"{what}: joint name(s) {', '.join(twice[:5])} given twice")
    missing = [j for j in joints if j not in index]
    if missing:
        raise BadMessage(f"{what}: joint(s) {', '.join(missing)} missing (has: "
                         f"{', '.join(msg.name[:20])})")
    out = np.array([values[index[j]] for j in joints], dtype=np.float64)
    if not np.all(np.isfinite(out)):
        raise BadMessage(f"{what}: non-finite {field} values {out.tolist()}")
    return out, stamp_ns(msg.header.stamp)


class TakenByTheNode(CallbackGroup):
    """Subscriptions the executor never waits on: the node takes their messages
    itself (`take_raw`) when it wants them, e.g. in its control timer. A flood on
    such a topic then costs the node nothing but the reader's (bounded) history."""

    def can_execute(self, entity) -> bool:
        return False

    def beginning_execution(self, entity) -> bool:
        return False

    def ending_execution(self, entity) -> None:
        pass


def take_raw(sub) -> bytes | None:
    """The next waiting serialized message of a raw subscription, or None."""
    taken = sub.handle.take_message(sub.msg_type, True)
    return None if taken is None else taken[0]


class Throttled:
    """A logger call at most every `period` s per key, decided before rclpy is asked:
    rclpy's own throttling inspects the caller's frame and source file on every call
    (~80 % of a flooded controller's time went there)."""

    def __init__(self, logger, period: float = 2.0):
        self.logger, self.period = logger, period
        self._last: dict[str, float] = {}

    def warning(self, key: str, text) -> None:
        """text: a string, or a callable giving it (not built when throttled)."""
        now = time.monotonic()
        if now - self._last.get(key, -1e9) >= self.period:
            self._last[key] = now
            self.logger.warning(text() if callable(text) else text)


def drain(subscriptions, handle) -> int:
    """Take every waiting message of each subscription and call handle(sub, msg).

    For observers of lock-step streams at ~1 kHz (recorder, demo): the rclpy
    executor costs ~1 ms per callback and falls behind; taking directly from the
    subscription (rclpy 7.1's Subscription.handle.take_message) keeps up, and with
    a reliable QoS nothing is lost. Returns the number of messages taken."""
    n = 0
    for sub in subscriptions:
        while True:
            taken = sub.handle.take_message(sub.msg_type, sub.raw)
            if taken is None:
                break
            handle(sub, taken[0])
            n += 1
    return n
