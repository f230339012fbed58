"""The homeokinetic node's parameters, ROS-free: the one table from which the node declares
them (node_params.declare), params files are checked (gso_experiments.scenario) and
docs/parameters.md is generated (scripts/param_table.py)."""

from __future__ import annotations

from gso_msgs_py.spec import JOINT_FIELDS, MODES, Param, ParamSpec

from .homeokinesis import CONTROLLERS, HomeokineticParams
from .state_file import MAX_SIZE

CONTROLLER = Param("controller", "homeokinetic", "the learning rule: homeokinetic (LpzRobots' "
                   "Sox, the paper's) | invertmotornstep (the 2007 reward runs' "
                   "InvertMotorNStep); docs/homeokinesis.md", choices=tuple(CONTROLLERS),
                   read_only=True)
NODE_PARAMS = (
    Param("mode", "realtime", "realtime (timer) | lockstep (answer each sensor message)",
          choices=MODES, read_only=True),
    Param("rate_hz", 100.0, "realtime: control rate on the node clock, Hz", 1.0, 10000.0,
          read_only=True),
    Param("n_sensors", 0, "number of sensors (the robot's); 0: from state_file, else "
          "from sensor_joints, else the size of the first sensor message", 0,
          MAX_SIZE, read_only=True),
    Param("n_motors", 0, "number of motors; 0: as many as sensors", 0, MAX_SIZE,
          read_only=True),
    Param("motor_names", [""], "names in the motor message ([''] : y0, y1, ...)",
          read_only=True),
    # a robot through ros2_control (README "Running on your robot")
    Param("sensor_joints", [""], "joints to read, in this order, by name from the sensor "
          "message (joint_state_broadcaster: any order, more joints; one missing: the "
          "message is rejected and counted). [''] : the values in message order, exactly "
          "n_sensors of them", read_only=True),
    Param("sensor_field", "position", "the JointState field read with sensor_joints",
          choices=JOINT_FIELDS, read_only=True),
    Param("sensor_scale", [1.0], "x_i = sensor_scale_i * (value_i - sensor_offset_i): maps "
          "the robot's units into about [-1, 1] (one value: for all sensors)",
          read_only=True),
    Param("sensor_offset", [0.0], "see sensor_scale (one value: for all sensors)",
          read_only=True),
    Param("motor_interface", "joint_state", "joint_state: y on `motors` (our bridge); "
          "float64_multi_array: also motor_scale * y as std_msgs/Float64MultiArray on "
          "`commands` (a forward_command_controller: remap commands:=/<name>/commands)",
          choices=("joint_state", "float64_multi_array"), read_only=True),
    Param("motor_scale", [1.0], "float64_multi_array: command_i = motor_scale_i * y_i, the "
          "robot's units (one value: for all motors)", read_only=True),
    Param("command_reliability", "reliable", "QoS of `commands`: reliable (what a "
          "forward_command_controller subscribes with) | best_effort (sensor data)",
          choices=("reliable", "best_effort"), read_only=True),
    Param("sensor_timeout", 0.5, "wall s without usable sensors before learning stops and "
          "the motors are zeroed", 0.01, 3600.0),
    Param("stamp_tolerance", 5.0, "a reading stamped further ahead of the node clock "
          "than this (s) is rejected (raise it for a robot whose clock runs ahead)", 0.0,
          1e6),
    Param("teaching_timeout", 0.5, "realtime: teaching older than this (wall s) is not "
          "applied", 0.01, 3600.0),
    Param("wait_for_teaching", False, "lockstep: wait for the teaching stamped for each "
          "step (deterministic guided runs)", read_only=True),
    Param("teaching_wait", 5.0, "lockstep: longest wait for a step's teaching, wall s from "
          "the first time that step was seen; after one expired wait the teacher counts as "
          "absent (no more waiting) until it publishes again", 0.0, 60.0),
    Param("guidance_start", 0.0, "sim time (s) from which gamma applies; before: gamma "
          "counts as 0", 0.0, 1e9),
    Param("state_file", "", "learned state: loaded at start if it exists, saved on "
          "shutdown, every save_period and on ~/save ('' : none)", read_only=True),
    Param("monitor_every", 1, "publish ~/errors, ~/C and ~/A every this many steps, each "
          "only while someone subscribes (heavy at lock-step speed; LpzRobots samples its "
          "inspectables at an interval too)", 1,
          1_000_000),
    Param("save_period", 30.0, "seconds (wall) between automatic saves (a failed save is "
          "retried at the next period); 0: only on shutdown and ~/save", 0.0, 1e6),
)


def core_specs(kind: str, given: dict | None = None) -> tuple[ParamSpec, ...]:
    """The controller's own parameters for a controller kind. A default that depends on
    another parameter is derived from the value given for that one (`given`: the values
    set by the user; Sox's causeaware: 0.01 with the extended model, else 0)."""
    if kind not in CONTROLLERS:
        raise ValueError(f"controller must be one of {', '.join(CONTROLLERS)}, got {kind!r}")
    pcls = CONTROLLERS[kind].params_class
    given = given or {}
    specs = []
    for spec in pcls.SPECS:
        if spec.name in pcls.DERIVED:
            probe = pcls(**{k: v for k, v in given.items()
                            if k in {s.name for s in pcls.SPECS} and k != spec.name})
            spec = ParamSpec(spec.name, getattr(probe, spec.name), spec.low, spec.high,
                             spec.description, spec.runtime, spec.choices)
        specs.append(spec)
    return tuple(specs)


def schema(given: dict | None = None) -> tuple[ParamSpec, ...]:
    """Every parameter of the node, for the controller kind `given` names (default Sox)."""
    given = given or {}
    return (CONTROLLER, *core_specs(given.get("controller", CONTROLLER.default), given),
            *NODE_PARAMS)


__all__ = ["CONTROLLER", "NODE_PARAMS", "core_specs", "schema", "HomeokineticParams"]
