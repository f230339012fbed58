"""The sim_bridge node's parameters, ROS-free: the one table from which the node declares
them, params files are checked (gso_experiments.scenario) and docs/parameters.md is
generated (scripts/param_table.py). The robot's parameters are the physics core's
(robots.ROBOT_PARAMS)."""

from __future__ import annotations

from gso_msgs_py.spec import MODES, Param

from .robots import ROBOT_PARAMS

PARAMS = (
    *ROBOT_PARAMS,  # (the robot's: the physics core owns them)
    Param("mode", "realtime", "realtime | lockstep", choices=MODES, read_only=True),
    Param("real_time_factor", 1.0, "realtime mode: simulated seconds per wall second",
          0.01, 1000.0),
    Param("publish_clock", True, "publish /clock (sim time) after each step", read_only=True),
    Param("motor_timeout", 0.5, "realtime: a motor command older than this (wall s) decays "
          "to zero", 0.01, 60.0),
    Param("lockstep_timeout", 0.5, "lockstep: re-publish x_t when no answer within this "
          "(wall s)", 0.01, 60.0),
    Param("on_divergence", "pause", "when the world diverges (a position, speed or spin "
          "beyond what the body reaches, a value not finite): pause (until ~/reset) | reset "
          "(start again at once); either way said in the log and /diagnostics",
          choices=("pause", "reset")),
    Param("duration", 0.0, "pause when sim time reaches this, s (0: run forever)", 0.0, 1e9),
    Param("start_paused", False, "start paused (use ~/pause and ~/step)", read_only=True),
    Param("odom_frame", "odom", "frame_id of odometry and of the markers", read_only=True),
    Param("marker_period", 0.05, "sim s between two ~/markers (robot) messages, sent only "
          "while someone subscribes; ~/arena (walls, obstacles) is latched", 0.001, 60.0),
    Param("base_frame", "base_link", "child_frame_id of odometry", read_only=True),
)
