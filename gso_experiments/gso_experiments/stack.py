"""`ros2 run gso_experiments stack`: the bridge, the controller and the scenario's
teacher as three ROS nodes in one process (what a component container does for C++
nodes), on one executor. Same nodes, names, topics, parameters and services as the
three-process launch - `ros2 topic echo`, `ros2 param set /homeokinetic gamma ...`
work alike - but a message between them does not cross processes, which makes a
lock-step run several times faster on a small machine (docs/benchmarks.md).

    ros2 run gso_experiments stack --ros-args \\
        --params-file params/spherical_distal.yaml -p mode:=lockstep

The teacher is the params file's `teacher` section (`kind`; none: no teacher node).
Parameters given with -p reach every node that declares them (mode, use_sim_time, ...);
a node-specific one goes into the params file.
The executor: in lock-step rclpy's EventsExecutor, in real time rclpy's default one
(the real-time controller takes its sensor readings itself, which the EventsExecutor
does not allow); `--executor` chooses.
"""

from __future__ import annotations

import argparse
import sys

from gso_msgs_py.node_main import EXECUTORS, by_mode, checked_args, run
from gso_msgs_py.node_params import NothingToRun, StartupError, refuse_unknown, unknown_overrides


def _check_params_files(ros_args: list[str]) -> None:
    """Every --params-file read (and checked, every key) as the in-process runner reads
    it (scenario.read_params_file); a later file may change only a few parameters."""
    from .scenario import read_params_file
    for i, arg in enumerate(ros_args[:-1]):
        if arg == "--params-file":
            try:
                read_params_file(ros_args[i + 1])
            except (OSError, ValueError) as exc:
                raise StartupError(str(exc)) from None


def main(argv: list[str] | None = None) -> None:
    from rclpy.utilities import remove_ros_args
    argv = checked_args(sys.argv if argv is None else argv)  # (before rcl parses them)
    p = argparse.ArgumentParser(prog="stack", description=__doc__.split("\n\n")[0])
    p.add_argument("--executor", choices=EXECUTORS,
                   help="default: events in lock-step, single_threaded in real time")
    a = p.parse_args(remove_ros_args(argv)[1:])
    ros_args = argv[argv.index("--ros-args"):] if "--ros-args" in argv else []

    def nodes():
        from gso_controller.controller_node import HomeokineticNode
        from gso_controller.teacher_nodes import TeacherNode
        from gso_sim_bridge.bridge_node import SimBridge
        _check_params_files(ros_args)
        # the controller first: it answers the bridge's first reading. A parameter given
        # here reaches all three nodes: it must be one of at least one of them
        built = [HomeokineticNode(strict_params=False)]
        try:
            built.append(TeacherNode(strict_params=False))
        except NothingToRun as exc:
            built[0].get_logger().info(str(exc))
        built.append(SimBridge(strict_params=False))
        known = set().union(*(n._parameters for n in built))
        unknown = set.intersection(*(set(unknown_overrides(n)) for n in built))
        refuse_unknown(built[0], sorted(unknown), known)
        return built
    run(nodes, args=argv, executor_kind=a.executor or by_mode)


if __name__ == "__main__":
    main()
