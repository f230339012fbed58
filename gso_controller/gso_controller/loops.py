"""The two ways the controller node steps (parameter `mode`), as two strategies over one
node: what takes the sensor stream, when a step is due, what the watchdog and a stale
stream do. Everything else (parsing, stamps, teaching, the step itself, monitoring) is
the node's and the same in both; the decisions are ROS-free in intake.py.

- Realtime: a `rate_hz` timer on the node clock (it follows /clock with use_sim_time)
  takes the waiting sensor messages itself, so a flood never queues in the executor,
  and steps on the newest usable one. Stale: learning stops, the motors are zeroed.
- Lockstep: each new reading is answered at once, or once the teaching stamped for it
  has come (bounded, intake.LockstepJoin); a reading already answered gets its answer
  again. Stale: the node waits (the bridge holds the physics until it is answered, and a
  zero command stamped like the last reading would be taken as that answer).
"""
from __future__ import annotations

import time

import numpy as np
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

import gso_msgs_py as contract
from gso_msgs_py.node_params import StartupError

from .intake import LockstepJoin

MAX_TAKE = 5000  # sensor messages taken per realtime tick at most (the reader keeps 200)


class Realtime:
    waits_for_teaching = False

    def __init__(self, node):
        self.node = node
        self.sub = node.create_subscription(
            JointState, contract.SENSORS, lambda _: None, contract.SENSOR_READER_QOS,
            raw=True, callback_group=contract.TakenByTheNode())
        node.create_timer(1.0 / node.cfg["rate_hz"], self.tick)

    def take(self) -> bool:
        """Take the waiting sensor messages (cheap, raw), then check them from the newest
        back until a usable reading is found; older ones are superseded and never parsed
        (a flood costs about the messages since the robot's last reading per tick). True
        if there is a reading not yet stepped on."""
        node = self.node
        waiting = []
        while len(waiting) < MAX_TAKE and (data := contract.take_raw(self.sub)):
            waiting.append(data)
        chosen = node.readings.choose(waiting, node.reading)
        if chosen is not None:
            node.use(chosen)
        return node.readings.fresh()

    def tick(self) -> None:
        node = self.node
        if self.take() and not node.stale:
            node.step(*node.readings.current)
        else:
            node.counters["ticks_without_reading"] += 1

    def teaching_arrived(self) -> None:
        pass  # used at the next tick

    def watchdog(self) -> None:
        self.take()  # keeps arrival and rejection current if the clock stops

    def went_stale(self, why: str) -> None:
        node = self.node
        node.get_logger().warning(
            f"{why} for {node.cfg['sensor_timeout']} s: learning stopped, motors zeroed")
        if node.ctl is None:  # (no size, so no motor command to zero)
            return
        stamp = node.readings.current[1] if node.readings.current else 0
        node.pub_motors.publish(contract.vector_msg(np.zeros(node.ctl.m),
                                                    node.motor_names(), stamp))
        if node.pub_commands is not None:
            node.pub_commands.publish(Float64MultiArray(data=[0.0] * node.ctl.m))


class Lockstep:
    def __init__(self, node):
        if node.cfg["motor_interface"] == "float64_multi_array":
            raise StartupError("motor_interface float64_multi_array is for a robot in "
                               "real time (its commands carry no stamp): use mode realtime")
        self.node = node
        self.join = LockstepJoin(node.board, node.counters, node.get_logger())
        self.sub = node.create_subscription(
            JointState, contract.SENSORS, self.on_sensors, contract.stream_qos("lockstep"),
            raw=True, event_callbacks=node.watch.events("sensors", False))

    @property
    def waits_for_teaching(self) -> bool:
        return self.node.cfg["wait_for_teaching"]

    def on_sensors(self, data: bytes) -> None:
        reading = self.node.reading(data)
        if reading is None:
            return
        self.node.use(reading)
        self.join.seen(reading[1], time.monotonic())
        self.try_step()

    def try_step(self) -> None:
        node = self.node
        reading = node.readings.current
        verdict = self.join.decide(
            reading, node.readings.last_stamp, time.monotonic(),
            needs_teaching=bool(reading) and self.waits_for_teaching
            and node.guided(reading[1]), wait=node.cfg["teaching_wait"])
        if verdict == "again":  # the bridge asks again (our answer was lost): learn once
            if node.last_answer is not None:
                node.pub_motors.publish(node.last_answer)
        elif verdict == "step":
            node.step(*reading)

    def teaching_arrived(self) -> None:
        self.try_step()

    def watchdog(self) -> None:
        self.try_step()  # a teaching wait may have expired

    def went_stale(self, why: str) -> None:
        node = self.node
        node.get_logger().warning(
            f"{why} for {node.cfg['sensor_timeout']} s: waiting for the bridge")


LOOPS = {"realtime": Realtime, "lockstep": Lockstep}
