"""The robots by name on each engine (no ROS import): the one place that knows which class
is which robot on which engine, above the base module (robots.py) and the engines
(mujoco_robots.py, ode_robots.py, mjcf_robot.py), which never import it.

    robot = make_robot("spherical", physics="ode", arena="none", seed=1)
    robot = robot_from_params({"robot": "twowheeled", "arena": "cluttered"})
"""

from __future__ import annotations

from .robots import Robot, RobotConfig, config_from_params


def robot_class(kind: str, physics: str) -> type[Robot]:
    """The class of a robot kind on an engine; ODE's raises ode_lib.OdeUnavailable (one
    line naming the package to install) where libode is missing."""
    if kind == "mjcf":
        from .mjcf_robot import MjcfRobot
        return MjcfRobot
    if physics == "ode":
        from . import ode_robots
        return ode_robots.BODIES[kind]
    from . import mujoco_robots
    return mujoco_robots.BODIES[kind]


def make_robot(kind: str, physics: str = "mujoco", **kwargs) -> Robot:
    """Robot by name (robots.ROBOT_NAMES) on an engine ('mujoco' | 'ode'); kwargs: the
    fields of RobotConfig (arena: a kind or an ArenaConfig)."""
    config = RobotConfig(robot=kind, physics=physics, **kwargs)
    return robot_class(kind, physics)(config)


def robot_from_params(cfg: dict, seed: int | None = None) -> Robot:
    """The robot the sim_bridge node builds from its parameters. Shared by the node and
    the in-process runner."""
    config = config_from_params(cfg, seed)
    return robot_class(config.robot, config.physics)(config)


__all__ = ["make_robot", "robot_class", "robot_from_params"]
