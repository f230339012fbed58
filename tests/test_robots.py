"""The robots on both engines: the physical behaviour the controller relies on, the
numbers of LpzRobots' ODE robots, and MuJoCo's calibration against them."""
from __future__ import annotations

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from gso_sim_bridge import ode_lib
from gso_sim_bridge.registry import make_robot
from gso_sim_bridge.robots import ArenaConfig

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

# CI (root) installs libode and must test the ODE core; elsewhere a missing libode skips
# these tests with the reason (make test sets GSO_REQUIRE_ODE where it installed libode)
if not ode_lib.available() and not os.environ.get("GSO_REQUIRE_ODE"):
    needs_ode = pytest.mark.skip(reason=f"libode is not installed ({ode_lib.INSTALL})")
else:
    needs_ode = pytest.mark.ode
ENGINES = [pytest.param("mujoco"), pytest.param("ode", marks=needs_ode)]


def world_push(robot, direction, steps):
    """Keep the masses displaced toward a world direction (open loop in the world frame):
    LpzRobots' servo puts mass i at -y_i along axis i, so y = -R^T direction."""
    xs = []
    for _ in range(steps):
        rot = robot.ground_truth().rotation
        xs.append(robot.step(-(rot.T @ direction)))
    return np.array(xs)


def drive(robot, y, seconds):
    """Open-loop wheel commands; per control step the floor loads and the speeds."""
    loads, speeds, airborne = [], [], 0
    for _ in range(round(seconds / robot.control_period)):
        robot.step(y)
        f = robot.floor_loads()
        loads.append([f.get("body", 0.0), f.get("wheel_left", 0.0), f.get("wheel_right", 0.0)])
        airborne += sum(loads[-1]) == 0
        gt = robot.ground_truth()
        speeds.append((math.hypot(*gt.linear_velocity[:2]), gt.angular_velocity[2]))
    return np.array(loads), np.array(speeds), airborne


def rolling_drive(robot, frequency, seconds=60.0):
    """Masses 1 and 2 driven round (sin, cos) at `frequency` Hz: the ball rolls about
    axis 3. Mean speed over the second half."""
    speeds = []
    for k in range(round(seconds / robot.control_period)):
        t = k * robot.control_period
        robot.step([math.sin(2 * math.pi * frequency * t), math.cos(2 * math.pi * frequency * t),
                    0.0])
        speeds.append(math.hypot(*robot.body_views.qvel[:2]))
    return float(np.mean(speeds[len(speeds) // 2:]))


# --- both engines -------------------------------------------------------------------------

@pytest.mark.parametrize("physics", ENGINES)
def test_spherical_rolls_metres_in_a_few_seconds_when_masses_are_held_displaced(physics):
    ball = make_robot("spherical", physics=physics, sensor_noise=0.0)
    world_push(ball, np.array([1.0, 0.0, 0.0]), 300)  # 3 s
    pos = ball.ground_truth().position
    assert pos[0] > 2.0, pos
    assert abs(pos[1]) < 0.3 * pos[0]


@pytest.mark.parametrize("physics", ENGINES)
def test_spherical_servo_puts_the_mass_at_minus_the_command_as_lpzrobots(physics):
    """LpzRobots' slider position is the shell's offset from the mass, so y = +1 drives
    mass 1 to -0.2 m on axis 1, and axis 1 then points up (x1 rises)."""
    ball = make_robot("spherical", physics=physics, sensor_noise=0.0)
    xs = np.array([ball.step([0.5, 0.0, 0.0]) for _ in range(100)])
    assert xs[-1, 0] > 0.3 and abs(xs[-1, 1]) < 1e-6, xs[-1]
    mass1 = next(s for s in ball.shapes(False) if s.name == "mass1")
    offset = ball.ground_truth().rotation.T @ np.subtract(mass1.position,
                                                          ball.ground_truth().position)
    # the target is -0.1 m; the mass hangs below the centre and sags further
    assert -0.16 < offset[0] < -0.08 and abs(offset[1]) < 1e-6, offset


@pytest.mark.parametrize("physics", ENGINES)
def test_spherical_rolling_about_axis_1_keeps_x1_near_zero_while_x2_x3_oscillate(physics):
    ball = make_robot("spherical", physics=physics, sensor_noise=0.0)
    xs = []
    for _ in range(500):
        rot = ball.ground_truth().rotation
        push = np.cross(rot[:, 0], [0.0, 0.0, 1.0])  # horizontal, perpendicular to axis 1
        xs.append(ball.step(-(rot.T @ (push / np.linalg.norm(push)))))
    xs = np.array(xs[100:])
    assert np.max(np.abs(xs[:, 0])) < 0.15
    assert np.std(xs[:, 1]) > 0.4 and np.std(xs[:, 2]) > 0.4
    w_body = ball.ground_truth().angular_velocity_body
    assert np.argmax(np.abs(w_body)) == 0  # major axis of rotation is axis 1


@pytest.mark.parametrize("physics", ENGINES)
def test_spherical_at_rest_with_only_noise_stays_nearly_still(physics):
    """(No rolling friction, as in ODE: noise-sized commands let it wander centimetres.)"""
    ball = make_robot("spherical", physics=physics, sensor_noise=0.05, seed=3)
    rng = np.random.default_rng(0)
    for _ in range(500):
        ball.step(0.05 * rng.uniform(-1, 1, 3))
    assert np.linalg.norm(ball.ground_truth().position[:2]) < 0.3


@pytest.mark.parametrize("physics", ENGINES)
def test_twowheeled_equal_commands_drive_straight(physics):
    bot = make_robot("twowheeled", physics=physics, sensor_noise=0.0)
    xs = [bot.step([0.8, 0.8]) for _ in range(500)]
    gt = bot.ground_truth()
    assert gt.position[0] > 5.0
    assert abs(gt.position[1]) < 0.05 and abs(gt.angular_velocity[2]) < 0.05
    np.testing.assert_allclose(np.mean(xs[100:], axis=0), [0.8, 0.8], atol=0.05)


@pytest.mark.parametrize("physics", ENGINES)
def test_twowheeled_hitting_a_wall_shows_in_the_wheel_speeds_and_it_is_held(physics):
    """At the hit the measured speeds fall far below the command; pushing on, the wall
    holds the robot and its wheels slip on the floor (Nimm2 in ODE: the front of the body
    is pressed down, the wheels keep a seventh of the weight and spin)."""
    bot = make_robot("twowheeled", physics=physics, arena="walls", sensor_noise=0.0)
    xs, ps = [], []
    for _ in range(600):  # 5 m to the east wall at ~3 m/s, then pushing
        xs.append(bot.step([1.0, 1.0]))
        ps.append(bot.ground_truth().position[0])
    assert np.min(np.array(xs)[100:300]) < 0.5  # the hit
    assert 4.3 < min(ps[300:]) and max(ps[300:]) < 4.7  # held by the wall (at 5 m - 0.5)


@pytest.mark.parametrize("physics", ENGINES)
def test_same_seed_and_motors_give_bit_identical_sensors(physics):
    def run(seed):
        bot = make_robot("spherical", physics=physics, seed=seed, sensor_noise=0.05)
        rng = np.random.default_rng(1)
        return np.array([bot.step(rng.uniform(-1, 1, 3)) for _ in range(300)])
    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


@pytest.mark.parametrize("physics", ENGINES)
def test_reset_with_seed_repeats_the_run_exactly(physics):
    bot = make_robot("twowheeled", physics=physics, arena="cluttered", seed=2)
    first = np.array([bot.step([0.7, 0.3]) for _ in range(100)])
    bot.reset(seed=2)
    again = np.array([bot.step([0.7, 0.3]) for _ in range(100)])
    assert np.array_equal(first, again)


@pytest.mark.parametrize("physics", ENGINES)
@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0], [0, 0], [0, 0, 0, 0]])
def test_non_finite_or_wrongly_sized_motors_raise_and_leave_physics_unchanged(bad, physics):
    ball = make_robot("spherical", physics=physics)
    for _ in range(20):
        ball.step([0.5, -0.5, 0.2])
    pose, t = np.concatenate(ball.body_views), ball.time
    with pytest.raises(ValueError):
        ball.step(bad)
    assert np.array_equal(pose, np.concatenate(ball.body_views)) and ball.time == t


@pytest.mark.parametrize("physics", ENGINES)
def test_motor_values_outside_unit_range_are_clipped(physics):
    a = make_robot("twowheeled", physics=physics, sensor_noise=0.0)
    b = make_robot("twowheeled", physics=physics, sensor_noise=0.0)
    for _ in range(50):
        xa, xb = a.step([5.0, -3.0]), b.step([1.0, -1.0])
    assert np.array_equal(xa, xb)
    np.testing.assert_array_equal(a.motors, [1.0, -1.0])


@pytest.mark.parametrize("physics", ENGINES)
def test_control_period_is_split_into_physics_substeps(physics):
    bot = make_robot("spherical", physics=physics, control_period=0.02, physics_substeps=5)
    bot.step([0, 0, 0])
    assert bot.time == pytest.approx(0.02) and bot.substeps == 5


@pytest.mark.parametrize("physics", ENGINES)
def test_scene_shapes_are_the_robots_parts_with_their_poses(physics):
    ball = make_robot("spherical", physics=physics, arena="walls")
    static, moving = ball.shapes(True), ball.shapes(False)
    assert [s.name for s in static] == ["wall_n", "wall_s", "wall_e", "wall_w"]  # no floor
    assert moving[0].name == "shell" and moving[0].scale == pytest.approx((1.0, 1.0, 1.0))
    assert len(moving) == 4 and all(s.kind == "sphere" for s in moving)  # shell, 3 masses
    np.testing.assert_allclose(moving[0].position, ball.ground_truth().position)
    axes = ball.body_axes()
    assert len(axes) == 3 and np.allclose(np.linalg.norm(np.subtract(axes[0][1], axes[0][0])),
                                          0.6)
    bot = make_robot("twowheeled", physics=physics)
    parts = {s.name: s for s in bot.shapes(False)}
    assert parts["body"].kind == "capsule" and parts["body"].scale == pytest.approx((0.5, 0.5,
                                                                                    0.5))
    w, x, y, z = parts["body"].quaternion  # the capsule lies along the driving direction
    assert abs(2 * (x * z + w * y)) == pytest.approx(1.0, abs=1e-6)


@pytest.mark.parametrize("physics", ENGINES)
def test_offscreen_png_and_gif_of_a_run_are_written(tmp_path, physics):
    from gso_sim_bridge.render import VideoRecorder, save_png
    bot = make_robot("twowheeled", physics=physics, arena="walls")
    png = save_png(bot, tmp_path / "scene.png", width=160, height=120)
    rec = VideoRecorder(bot, tmp_path / "run.gif", every=5, width=160, height=120)
    for _ in range(50):
        bot.step([0.6, 0.4])
        rec.capture()
    gif = rec.close()
    assert png.stat().st_size > 1000 and gif.stat().st_size > 1000
    import imageio.v2 as imageio
    frames = imageio.mimread(gif)
    assert len(frames) == 10 and not np.array_equal(frames[0], frames[-1])


# --- ODE: LpzRobots' numbers -----------------------------------------------------------

@needs_ode
def test_ode_twowheeled_drives_near_kinematic_speed_keeping_its_load_split():
    """Nimm2 in ODE: the body drags (half the weight, plastic), the wheels grip (rubber),
    (1, 1) reaches ~2.9 m/s; four equal contact springs share the load 50/25/25 %."""
    bot = make_robot("twowheeled", physics="ode", sensor_noise=0.0)
    loads, speeds, _ = drive(bot, [1.0, 1.0], 10.0)
    assert speeds[-1, 0] >= 2.8, speeds[-1]
    share = loads[50:].mean(axis=0) / bot.weight
    np.testing.assert_allclose(share, [0.5, 0.25, 0.25], atol=0.02)
    assert bot.airborne_steps <= 12  # the 5 cm drop at the start (Nimm2::placeIntern)
    airborne_then = bot.airborne_steps
    drive(bot, [1.0, 1.0], 2.0)
    assert bot.airborne_steps == airborne_then  # driving: never off the floor


@needs_ode
def test_ode_twowheeled_at_rest_sinks_and_shares_as_lpzrobots_springs():
    bot = make_robot("twowheeled", physics="ode", sensor_noise=0.0)
    loads, _, _ = drive(bot, [0.0, 0.0], 2.0)
    assert sum(loads[-1]) == pytest.approx(bot.weight, rel=0.01)
    np.testing.assert_allclose(loads[-1] / bot.weight, [0.5, 0.25, 0.25], atol=0.01)
    # 43.2 N on four springs of 2000 N/m, plus ODE's 1 mm contact surface layer
    assert 0.25 - bot.body_views.xpos[2] == pytest.approx(43.16 / 4 / 2000 + 0.001, abs=5e-4)


@needs_ode
def test_ode_twowheeled_turns_on_the_spot_at_lpzrobots_rate():
    bot = make_robot("twowheeled", physics="ode", sensor_noise=0.0)
    _, speeds, _ = drive(bot, [1.0, -1.0], 10.0)
    assert speeds[-1, 1] == pytest.approx(-8.3, abs=0.15)
    assert np.linalg.norm(bot.ground_truth().position[:2]) < 0.1


@needs_ode
def test_ode_spherical_rolling_mass_drive_speeds():
    """Masses 1 and 2 driven round: 1.57 m/s at 0.5 Hz, 2.6 m/s at 2 Hz (LpzRobots' ball:
    the servo of servo.py, a plastic shell on a plastic floor)."""
    assert rolling_drive(make_robot("spherical", physics="ode", sensor_noise=0.0),
                         0.5) == pytest.approx(1.57, abs=0.03)
    assert rolling_drive(make_robot("spherical", physics="ode", sensor_noise=0.0),
                         2.0) == pytest.approx(2.59, abs=0.1)


@needs_ode
def test_ode_spherical_free_run_rolls_about_one_metre_per_second():
    """Closed loop, gamma 0, 2012 defaults (100 Hz, plastic): ~1.1 m/s (our MuJoCo model of
    earlier sessions rolled at 6; LpzRobots' speed reward is neutral at 4)."""
    from gso_experiments.runner import run
    from gso_experiments.scenario import load_scenario
    sc = load_scenario("spherical_free").with_overrides(minutes=5, seed=0, physics="ode")
    v = np.linalg.norm(run(sc).trajectory.linear_velocity[6000:, :2], axis=1)
    assert 0.7 < v.mean() < 1.5, v.mean()


def test_missing_libode_is_one_line_naming_the_package():
    code = ("from gso_sim_bridge.registry import make_robot\n"
            "from gso_sim_bridge.ode_lib import OdeUnavailable\n"
            "try:\n    make_robot('spherical', physics='ode')\n"
            "except OdeUnavailable as e:\n    print(e)\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         env={**os.environ, "GSO_LIBODE": "/nonexistent/libode.so"}, check=True)
    assert out.stdout.strip().endswith("sudo apt-get install libode8"), out.stdout
    assert len(out.stdout.strip().splitlines()) == 1


# --- MuJoCo calibrated against ODE (docs/physics.md) -------------------------------------

@needs_ode
@pytest.mark.parametrize("y, tolerance", [((1.0, 1.0), 0.05), ((1.0, -1.0), 0.05),
                                          ((0.5, 0.5), 0.05), ((1.0, 0.0), 0.15)])
def test_mujoco_twowheeled_open_loop_within_tolerance_of_ode(y, tolerance):
    end = {}
    for physics in ("ode", "mujoco"):
        _, speeds, _ = drive(make_robot("twowheeled", physics=physics, sensor_noise=0.0), y,
                             10.0)
        end[physics] = speeds[-1]
    ref = end["ode"]
    key = 1 if y[0] == -y[1] else 0  # turning on the spot: the rate, else the speed
    assert end["mujoco"][key] == pytest.approx(ref[key], rel=tolerance), end


def test_mujoco_twowheeled_keeps_floor_contact_and_load_split_while_driving():
    bot = make_robot("twowheeled", sensor_noise=0.0)
    loads, speeds, airborne = drive(bot, [1.0, 1.0], 5.0)
    assert airborne == 0
    np.testing.assert_allclose(loads[20:].mean(axis=0) / bot.weight, [0.5, 0.25, 0.25],
                               atol=0.04)
    loads, _, _ = drive(make_robot("twowheeled", sensor_noise=0.0), [0.0, 0.0], 1.0)
    np.testing.assert_allclose(loads[-1] / bot.weight, [0.5, 0.25, 0.25], atol=0.04)


@needs_ode
def test_mujoco_spherical_slow_rolling_drive_equals_ode():
    speed = {p: rolling_drive(make_robot("spherical", physics=p, sensor_noise=0.0), 0.5)
             for p in ("ode", "mujoco")}
    assert speed["mujoco"] == pytest.approx(speed["ode"], rel=0.03), speed


# --- arena and noise -----------------------------------------------------------------------

def test_obstacle_layout_is_seeded_and_keeps_the_start_clear():
    a = ArenaConfig("cluttered", layout_seed=1).obstacle_layout()
    assert a == ArenaConfig("cluttered", layout_seed=1).obstacle_layout()
    assert a != ArenaConfig("cluttered", layout_seed=2).obstacle_layout()
    assert len(a) == 12
    assert all(np.hypot(x, y) > 1.5 for x, y, *_ in a)


def test_unknown_robot_engine_or_arena_is_refused_with_reason():
    with pytest.raises(ValueError, match="robot must be one of"):
        make_robot("hexapod")
    with pytest.raises(ValueError, match="physics must be one of"):
        make_robot("spherical", physics="bullet")
    with pytest.raises(ValueError, match="arena must be one of"):
        make_robot("spherical", arena="maze")
    with pytest.raises(ValueError, match="sensor_noise"):
        make_robot("spherical", sensor_noise=-1.0)


def test_the_robots_bounds_are_the_bridge_parameters_bounds():
    """One owner: the physics core's RobotConfig refuses just beyond every bound the
    sim_bridge node declares, and takes the bound itself (they were checked twice, with
    other bounds: pendular_range 0.005 or motor_power 0.5 built a robot the node refused)."""
    from gso_sim_bridge import bridge_params
    from gso_sim_bridge.robots import ROBOT_PARAMS, RobotConfig, config_from_params
    declared = {p.name: p for p in bridge_params.PARAMS}
    checked = 0
    for spec in ROBOT_PARAMS:
        assert declared[spec.name] is spec
        if isinstance(spec.default, bool) or not isinstance(spec.default, (int, float)):
            continue
        for bound, step in ((spec.low, -1), (spec.high, 1)):
            if bound is None:
                continue
            inside = bound if isinstance(spec.default, float) else int(bound)
            outside = inside + step * (max(abs(bound), 1.0) * 1e-3 if isinstance(
                spec.default, float) else 1)
            if spec.name == "control_period":  # (a physics step must fit: given substeps)
                extra = {"physics_substeps": 100}
            else:
                extra = {}
            config_from_params({spec.name: inside, **extra})
            with pytest.raises(ValueError, match=spec.name):
                config_from_params({spec.name: outside, **extra})
            checked += 1
    assert checked >= 18
    with pytest.raises(ValueError, match="pendular_range must be >= 0.01"):
        RobotConfig(pendular_range=0.005)


def test_too_many_obstacles_for_the_arena_is_refused():
    with pytest.raises(ValueError, match="cannot place"):
        ArenaConfig("cluttered", obstacles=200).obstacle_layout()


def test_coloured_noise_drawn_in_blocks_equals_one_draw_per_step():
    """The block draw is an optimisation only: the same numbers as the formula
    n <- n + sqrt(tau) U(-1, 1) sigma - tau n with one U draw per step, same seed."""
    from gso_sim_bridge.robots import ColouredNoise
    noise = ColouredNoise(3, 0.05, tau=0.1, seed=11)
    rng, state = np.random.default_rng(11), np.zeros(3)
    for _ in range(2 * ColouredNoise.BLOCK + 7):  # across block borders
        state += math.sqrt(0.1) * rng.uniform(-1.0, 1.0, 3) * 0.05 - 0.1 * state
        assert np.array_equal(noise.sample(), state)
    noise.reset(11)
    assert np.array_equal(noise.sample(), ColouredNoise(3, 0.05, seed=11).sample())


@pytest.mark.parametrize("physics", ENGINES)
def test_a_world_that_diverges_is_found_at_the_step_and_a_1_s_step_is_refused(physics):
    """(ODE, control_period 1 s in one physics step, motor_power 1000, bang-bang: the
    ball at abs z = 4.96e6 m after 600 steps, every value finite, published as physics.)"""
    from gso_sim_bridge.errors import PhysicsDiverged
    with pytest.raises(ValueError, match="longer than 0.02 s.*physics_substeps to >= 50"):
        make_robot("spherical", physics=physics, control_period=1.0, physics_substeps=1)
    r = make_robot("spherical", physics=physics, control_period=0.02, physics_substeps=1,
                   motor_power=1000.0, pendular_range=0.4)
    with pytest.raises(PhysicsDiverged, match=f"the {physics} world diverged at t = "):
        for k in range(3000):
            r.step(np.array([1.0, -1.0, 1.0]) * (1 if (k // 3) % 2 else -1))
    steps = r.steps
    r.reset()
    assert r.steps == 0 and steps < 3000
    r.step(np.zeros(3))  # after a reset, physics again


@pytest.mark.light
def test_the_chatter_counter_keeps_the_physics_and_finds_the_mujoco_wheels_chatter():
    """scripts/wheel_chatter.py steps the MuJoCo TwoWheeled one physics step at a time: the
    same trajectory bit for bit; and in the run docs/results.md explains (cross-motor
    teaching at gamma 0.1, the model's 1 ms step) it finds the wheels reversing at every
    physics step while the robot stands."""
    import importlib.util

    from gso_experiments.runner import Episode
    from gso_experiments.scenario import load_scenario
    spec = importlib.util.spec_from_file_location(
        "wheel_chatter", Path(__file__).resolve().parents[1] / "scripts" / "wheel_chatter.py")
    chatter = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(chatter)
    rng = np.random.default_rng(2)
    ys = rng.uniform(-1, 1, (300, 2))
    plain, counted = (make_robot("twowheeled", physics="mujoco", seed=1) for _ in range(2))
    chatter.counting(counted)
    for y in ys:
        assert np.array_equal(plain.step(y), counted.step(y))
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=1, gamma=0.1, seed=0)
    ep = Episode(sc)
    ep.advance(6000)
    seen = chatter.counting(ep.robot)
    ep.advance(100)
    assert np.mean(seen) > 0.5, np.mean(seen)
    assert np.abs(ep.robot.wheel_speeds()).min() > 0.5  # turning fast ...
    assert np.hypot(*ep.robot.ground_truth().linear_velocity[:2]) < 0.05  # ... standing
