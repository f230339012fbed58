"""`ros2 run gso_experiments stack`: the bridge, the controller and the scenario's
teacher as three ROS nodes in one process (what a component container does for C++
nodes), on one executor. Same nodes, names, topics, parameters and services as the
three-process launch - `ros2 topic echo`, `ros2 param set /homeokinetic gamma ...`
work alike - but a message between them does not cross processes, which makes a
lock-step run several times faster on a small machine (docs/benchmarks.md).

    ros2 run gso_experiments stack --ros-args \\
        --params-file params/spherical_distal.yaml -p mode:=lockstep

The teacher is the params file's `scenario: teacher:` entry, or `--teacher KIND`
(`none`: no teacher). Parameters given with -p reach every node that declares them
(mode, use_sim_time, ...); a node-specific one goes into the params file.
The executor: in lock-step rclpy's EventsExecutor, in real time rclpy's default one
(the real-time controller takes its sensor readings itself, which the EventsExecutor
does not allow); `--executor` chooses.
"""

from __future__ import annotations

import argparse
import sys

import yaml

from gso_msgs_py.node_main import EXECUTORS, by_mode, run
from gso_msgs_py.node_params import StartupError


def _teacher_of(ros_args: list[str]) -> str:
    """The scenario's teacher from the first --params-file (or 'none')."""
    for i, arg in enumerate(ros_args[:-1]):
        if arg == "--params-file":
            try:
                doc = yaml.safe_load(open(ros_args[i + 1])) or {}
            except (OSError, yaml.YAMLError) as exc:
                raise StartupError(f"cannot read {ros_args[i + 1]}: {exc}") from None
            for key, section in doc.items():
                if key.rsplit("/", 1)[-1] == "scenario" and isinstance(section, dict):
                    return (section.get("ros__parameters") or {}).get("teacher", "none")
    return "none"


def main(argv: list[str] | None = None) -> None:
    from rclpy.utilities import remove_ros_args
    argv = sys.argv if argv is None else argv
    p = argparse.ArgumentParser(prog="stack", description=__doc__.split("\n\n")[0])
    p.add_argument("--teacher", help="teacher kind (default: the params file's scenario "
                   "teacher); none: no teacher")
    p.add_argument("--executor", choices=EXECUTORS,
                   help="default: events in lock-step, single_threaded in real time")
    a = p.parse_args(remove_ros_args(argv)[1:])
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []

    def nodes():
        from gso_controller.controller_node import HomeokineticNode
        from gso_controller.teacher_nodes import TeacherNode
        from gso_controller.teachers import TEACHERS
        from gso_sim_bridge.bridge_node import SimBridge
        kind = a.teacher or _teacher_of(ros_args)
        if kind != "none" and kind not in TEACHERS:
            raise StartupError(f"teacher must be none or one of {', '.join(TEACHERS)}, "
                               f"got {kind!r}")
        # the controller first: it answers the bridge's first reading
        built = [HomeokineticNode()]
        if kind != "none":
            built.append(TeacherNode(kind))
        built.append(SimBridge())
        return built
    run(nodes, args=argv, executor_kind=a.executor or by_mode)


if __name__ == "__main__":
    main()
