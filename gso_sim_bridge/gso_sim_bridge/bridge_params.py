"""The sim_bridge node's parameters, ROS-free: the one table from which the node declares
them, params files are checked (gso_experiments.scenario) and docs/parameters.md is
generated (scripts/param_table.py). The robot's defaults are the physics core's
(robots.BRIDGE_DEFAULTS)."""

from __future__ import annotations

from gso_msgs_py.spec import MODES, Param

from .robots import ARENA_SIZE_RANGE, ARENAS, BRIDGE_DEFAULTS, PHYSICS, ROBOTS, SUBSTANCES

D = BRIDGE_DEFAULTS  # the physics core owns the defaults
PARAMS = (
    Param("robot", D["robot"], "robot model", choices=tuple(ROBOTS), read_only=True),
    Param("model", D["model"], "robot mjcf: the MJCF file, a path or PACKAGE:PATH in an "
          "installed Python package (gymnasium:envs/mujoco/assets/ant.xml); motors: its "
          "actuators as position servos, sensors: their joints' positions", read_only=True),
    Param("physics", D["physics"], "physics engine: mujoco | ode (libode, LpzRobots' engine, "
          "its robots built as LpzRobots builds them)", choices=PHYSICS, read_only=True),
    Param("arena", D["arena"], "arena: none | walls | cluttered", choices=ARENAS,
          read_only=True),
    Param("arena_size", D["arena_size"], "half side length of the square arena, m",
          *ARENA_SIZE_RANGE, read_only=True),
    Param("obstacles", D["obstacles"], "number of obstacles in the cluttered arena", 0, 200,
          read_only=True),
    Param("arena_seed", D["arena_seed"], "seed of the obstacle layout", 0, 2**31 - 1,
          read_only=True),
    Param("seed", D["seed"], "seed of the sensor noise (used at start and by ~/reset)", 0,
          2**31 - 1),
    Param("control_period", D["control_period"], "control period, s (one sensor message "
          "each)", 1e-4, 1.0, read_only=True),
    Param("physics_substeps", D["physics_substeps"], "physics steps per control period (0: "
          "the engine's step: MuJoCo 2.5 ms, ODE 10 ms as LpzRobots)", 0, 1000, read_only=True),
    Param("sensor_noise", D["sensor_noise"], "sigma of the coloured uniform sensor noise",
          0.0, 1.0, read_only=True),
    Param("noise_tau", D["noise_tau"], "tau of the coloured noise (LpzRobots: 0.1; the 2007 "
          "reward runs: 0.25)", 1e-3, 1.0, read_only=True),
    Param("pendular_range", D["pendular_range"], "spherical: reach of each mass along its "
          "axis, in diameters (LpzRobots' pendularrange)", 0.01, 0.4, read_only=True),
    Param("motor_power", D["motor_power"], "spherical: servo gain per kg of mass, N/m, also "
          "its force limit per kg (LpzRobots' motorpowerfactor)", 1.0, 1000.0, read_only=True),
    Param("substance", D["substance"], "spherical: the shell's surface, plastic (LpzRobots' "
          "default) | foam (the 2007 reward runs; physics ode)", choices=SUBSTANCES,
          read_only=True),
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
