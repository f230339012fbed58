"""MuJoCo robots: the physical behaviour the controller relies on."""
from __future__ import annotations

import numpy as np
import pytest

from gso_sim_bridge.robots import ArenaConfig, make_robot


def world_push(robot, direction, steps):
    """Keep the masses displaced toward a world direction (open loop in the world frame)."""
    xs = []
    for _ in range(steps):
        rot = robot.ground_truth().rotation
        xs.append(robot.step(rot.T @ direction))
    return np.array(xs)


def test_spherical_rolls_metres_in_a_few_seconds_when_masses_are_held_displaced():
    ball = make_robot("spherical", sensor_noise=0.0)
    world_push(ball, np.array([1.0, 0.0, 0.0]), 300)  # 3 s
    pos = ball.ground_truth().position
    assert pos[0] > 2.0, pos
    assert abs(pos[1]) < 0.3 * pos[0]


def test_spherical_rolling_about_axis_1_keeps_x1_near_zero_while_x2_x3_oscillate():
    ball = make_robot("spherical", sensor_noise=0.0)
    xs = []
    for _ in range(500):
        rot = ball.ground_truth().rotation
        axis1 = rot[:, 0]
        push = np.cross(axis1, [0.0, 0.0, 1.0])  # horizontal, perpendicular to axis 1
        push /= np.linalg.norm(push)
        xs.append(ball.step(rot.T @ push))
    xs = np.array(xs[100:])
    assert np.max(np.abs(xs[:, 0])) < 0.15
    assert np.std(xs[:, 1]) > 0.4 and np.std(xs[:, 2]) > 0.4
    w_body = ball.ground_truth().angular_velocity_body
    assert np.argmax(np.abs(w_body)) == 0  # major axis of rotation is axis 1


def test_spherical_at_rest_with_only_noise_stays_nearly_still():
    ball = make_robot("spherical", sensor_noise=0.05, seed=3)
    rng = np.random.default_rng(0)
    for _ in range(500):
        ball.step(0.05 * rng.uniform(-1, 1, 3))
    assert np.linalg.norm(ball.ground_truth().position[:2]) < 0.1


def contact_loads(bot):
    """Normal force (N) on each robot geom from the floor."""
    import mujoco
    m, d, f = bot.model, bot.data, np.zeros(6)
    loads = {}
    for i in range(d.ncon):
        c = d.contact[i]
        if 0 not in (c.geom1, c.geom2):  # geom 0 is the floor
            continue
        mujoco.mj_contactForce(m, d, i, f)
        name = m.geom(c.geom2 if c.geom1 == 0 else c.geom1).name
        loads[name] = loads.get(name, 0.0) + f[0]
    return loads


def test_twowheeled_at_rest_shares_its_weight_as_lpzrobots_springs_do():
    """Nimm2 in ODE: four equal contact springs (capsule ends, two wheels)."""
    bot = make_robot("twowheeled", sensor_noise=0.0)
    for _ in range(100):
        bot.step([0.0, 0.0])
    loads = contact_loads(bot)
    weight = sum(bot.model.body_mass) * 9.81
    assert sum(loads.values()) == pytest.approx(weight, rel=0.02)
    assert 0.4 < loads["body"] / weight < 0.6, loads  # the body touches the floor
    assert loads["wheel_left"] == pytest.approx(loads["wheel_right"], rel=0.05)
    assert 0.2 < loads["wheel_left"] / weight < 0.3, loads


def test_twowheeled_equal_commands_drive_straight_and_the_dragging_body_makes_wheels_slip():
    bot = make_robot("twowheeled", sensor_noise=0.0)
    xs = []
    for _ in range(500):
        xs.append(bot.step([0.8, 0.8]))
    gt = bot.ground_truth()
    assert gt.position[0] > 3.0
    assert abs(gt.position[1]) < 0.05
    assert abs(gt.angular_velocity[2]) < 0.05
    # 0.8 * 12 rad/s * 0.25 m = 2.4 m/s at the rims; the body drags, the wheels slip
    assert np.linalg.norm(gt.linear_velocity[:2]) < 2.0
    np.testing.assert_allclose(np.mean(xs[100:], axis=0), [0.8, 0.8], atol=0.15)


def test_twowheeled_opposite_commands_turn_on_the_spot():
    bot = make_robot("twowheeled", sensor_noise=0.0)
    for _ in range(200):
        bot.step([0.5, -0.5])
    gt = bot.ground_truth()
    assert np.linalg.norm(gt.position[:2]) < 0.1
    assert abs(gt.angular_velocity[2]) > 2.0


def test_twowheeled_pushing_a_wall_makes_measured_speed_differ_from_command():
    bot = make_robot("twowheeled", arena="walls", sensor_noise=0.0)
    for _ in range(1000):  # 5 m to the east wall at ~1 m/s, then pushing
        x = bot.step([1.0, 1.0])
    assert bot.ground_truth().position[0] > 4.0
    assert np.all(np.abs(x) < 0.5), x  # commanded 1.0


def test_same_seed_and_motors_give_bit_identical_sensors():
    def run(seed):
        bot = make_robot("spherical", seed=seed, sensor_noise=0.05)
        rng = np.random.default_rng(1)
        return np.array([bot.step(rng.uniform(-1, 1, 3)) for _ in range(300)])
    a, b, c = run(7), run(7), run(8)
    assert np.array_equal(a, b)
    assert not np.array_equal(a, c)


def test_reset_with_seed_repeats_the_run_exactly():
    bot = make_robot("twowheeled", arena="cluttered", seed=2)
    first = np.array([bot.step([0.7, 0.3]) for _ in range(100)])
    bot.reset(seed=2)
    again = np.array([bot.step([0.7, 0.3]) for _ in range(100)])
    assert np.array_equal(first, again)


@pytest.mark.parametrize("bad", [[np.nan, 0, 0], [0, np.inf, 0], [0, 0], [0, 0, 0, 0]])
def test_non_finite_or_wrongly_sized_motors_raise_and_leave_physics_unchanged(bad):
    ball = make_robot("spherical")
    for _ in range(20):
        ball.step([0.5, -0.5, 0.2])
    qpos, qvel, t = ball.data.qpos.copy(), ball.data.qvel.copy(), ball.time
    with pytest.raises(ValueError):
        ball.step(bad)
    assert np.array_equal(qpos, ball.data.qpos) and np.array_equal(qvel, ball.data.qvel)
    assert ball.time == t


def test_motor_values_outside_unit_range_are_clipped():
    a, b = make_robot("twowheeled", sensor_noise=0.0), make_robot("twowheeled", sensor_noise=0.0)
    for _ in range(50):
        xa, xb = a.step([5.0, -3.0]), b.step([1.0, -1.0])
    assert np.array_equal(xa, xb)
    np.testing.assert_array_equal(a.motors, [1.0, -1.0])


def test_obstacle_layout_is_seeded_and_keeps_the_start_clear():
    a = ArenaConfig("cluttered", layout_seed=1).obstacle_layout()
    assert a == ArenaConfig("cluttered", layout_seed=1).obstacle_layout()
    assert a != ArenaConfig("cluttered", layout_seed=2).obstacle_layout()
    assert len(a) == 12
    assert all(np.hypot(x, y) > 1.5 for x, y, *_ in a)


def test_unknown_robot_or_arena_is_refused_with_reason():
    with pytest.raises(ValueError, match="robot must be one of"):
        make_robot("hexapod")
    with pytest.raises(ValueError, match="arena must be one of"):
        make_robot("spherical", arena="maze")
    with pytest.raises(ValueError, match="sensor_noise"):
        make_robot("spherical", sensor_noise=-1.0)


def test_control_period_is_split_into_physics_substeps():
    bot = make_robot("spherical", control_period=0.02, physics_substeps=5)
    bot.step([0, 0, 0])
    assert bot.time == pytest.approx(0.02)
    assert bot.model.opt.timestep == pytest.approx(0.004)


def test_offscreen_png_and_gif_of_a_run_are_written(tmp_path):
    from gso_sim_bridge.render import VideoRecorder, save_png
    bot = make_robot("twowheeled", arena="walls")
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


def test_too_many_obstacles_for_the_arena_is_refused():
    with pytest.raises(ValueError, match="cannot place"):
        ArenaConfig("cluttered", obstacles=200).obstacle_layout()


def test_coloured_noise_drawn_in_blocks_equals_one_draw_per_step():
    """The block draw is an optimisation only: the same numbers as the formula
    n <- n + sqrt(tau) U(-1, 1) sigma - tau n with one U draw per step, same seed."""
    import math

    from gso_sim_bridge.robots import ColouredNoise
    noise = ColouredNoise(3, 0.05, tau=0.1, seed=11)
    rng, state = np.random.default_rng(11), np.zeros(3)
    for _ in range(2 * ColouredNoise.BLOCK + 7):  # across block borders
        state += math.sqrt(0.1) * rng.uniform(-1.0, 1.0, 3) * 0.05 - 0.1 * state
        assert np.array_equal(noise.sample(), state)
    noise.reset(11)
    assert np.array_equal(noise.sample(), ColouredNoise(3, 0.05, seed=11).sample())


def test_scene_shapes_are_the_models_geoms_with_their_poses():
    from gso_sim_bridge.scene import body_axes, shapes
    ball = make_robot("spherical", arena="walls")
    static = shapes(ball.model, ball.data, True)
    moving = shapes(ball.model, ball.data, False)
    assert [s.name for s in static] == ["wall_n", "wall_s", "wall_e", "wall_w"]  # no floor
    assert moving[0].name == "shell" and moving[0].scale == (1.0, 1.0, 1.0)
    assert len(moving) == 4 and all(s.kind == "sphere" for s in moving)  # shell, 3 masses
    np.testing.assert_allclose(moving[0].position, ball.ground_truth().position)
    axes = body_axes(ball.model, ball.data)
    assert len(axes) == 3 and np.allclose(np.linalg.norm(np.subtract(axes[0][1], axes[0][0])),
                                          0.6)
