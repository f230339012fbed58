"""Scenarios, the in-process runner and sweeps that lose nothing."""
from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from gso_experiments import sweep as sweep_mod
from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario, scenario_names
from gso_sim_bridge import ode_lib
from gso_sim_bridge.registry import make_robot

ODE = ode_lib.available()
pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)


def test_every_scenario_of_params_loads_with_its_teacher():
    names = scenario_names()
    for expected in ("spherical_free", "spherical_distal", "spherical_reward_speed",
                     "spherical_reward_spin", "twowheeled_motor_teaching",
                     "twowheeled_cross_motor"):
        assert expected in names
    sc = load_scenario("spherical_distal")
    assert sc.teacher == "sensor_teacher" and sc.teacher_params["rule"] == ["0", "keep", "keep"]
    assert sc.duration == 3600.0 and sc.controller["guidance_start"] == 600.0
    short = sc.with_overrides(minutes=6)
    assert short.controller["guidance_start"] == 60.0 and short.measure_from == 60.0


def test_missing_scenario_is_a_clear_error():
    with pytest.raises(FileNotFoundError, match="no scenario 'nope'"):
        load_scenario("nope")


def test_same_seed_same_run_different_seed_different_run():
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.2, gamma=0.1)
    a, b = run(sc), run(sc)
    c = run(sc.with_overrides(seed=1))
    assert np.array_equal(a.trajectory.x, b.trajectory.x)
    assert not np.array_equal(a.trajectory.x, c.trajectory.x)
    assert a.summary == b.summary


@pytest.mark.parametrize("name", ["spherical_free", "spherical_distal", "spherical_reward_speed",
                                  "spherical_reward_spin",
                                  "twowheeled_motor_teaching", "twowheeled_cross_motor"])
def test_each_scenario_runs_and_summarises(name):
    res = run(load_scenario(name).with_overrides(minutes=0.3, gamma=0.05), record=False)
    s = res.summary
    assert s["controller_state_finite"] and s["samples"] > 0
    assert (s["teaching_error"] is not None) == (name in ("spherical_distal",
                                                          "twowheeled_motor_teaching",
                                                          "twowheeled_cross_motor"))
    assert ("share_per_axis" in s) == name.startswith("spherical")


def test_sweep_writes_each_run_resumes_and_reports_a_failed_run(tmp_path, monkeypatch):
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.1)
    doc = sweep_mod.sweep(sc, [0.0, 0.1], 2, tmp_path, workers=2, show_progress=False)
    assert doc["total_runs"] == 4 and not doc["failed"]
    assert sorted(p.name for p in (tmp_path / "runs").glob("*.json")) == [
        "g0.0_s0.json", "g0.0_s1.json", "g0.1_s0.json", "g0.1_s1.json"]
    first = (tmp_path / "runs" / "g0.1_s1.json").read_text()
    assert json.loads(first)["summary"]["coverage_cells"] > 0
    assert (tmp_path / "runs.csv").read_text().count("\n") == 5
    stamp = (tmp_path / "runs" / "g0.1_s1.json").stat().st_mtime_ns

    real_run = sweep_mod.run

    def flaky(scenario, **kw):  # one seed breaks: reported, the others go on
        if scenario.bridge["seed"] == 1:
            raise RuntimeError("injected failure")
        return real_run(scenario, **kw)
    monkeypatch.setattr(sweep_mod, "run", flaky)
    doc = sweep_mod.sweep(sc, [0.0, 0.1, 0.3], 2, tmp_path, workers=1, show_progress=False)
    assert [f["run"] for f in doc["failed"]] == ["g0.3_s1"]
    assert "injected failure" in (tmp_path / "runs" / "g0.3_s1.error.json").read_text()
    assert doc["total_runs"] == 5  # 4 earlier + g0.3_s0
    assert (tmp_path / "runs" / "g0.1_s1.json").stat().st_mtime_ns == stamp  # not redone
    rel = doc["per_gamma"]["0.1"]["coverage_relative"]["mean"]
    assert rel > 0


def test_sweep_refuses_a_folder_with_runs_of_another_length(tmp_path):
    # (another parameter set with the same name: refused, so its tables are not overwritten)
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.05)
    sweep_mod.sweep(sc, [0.0], 1, tmp_path, workers=1, show_progress=False)
    with pytest.raises(ValueError, match="another --out"):
        sweep_mod.sweep(sc.with_overrides(minutes=0.1), [0.0], 1, tmp_path, workers=1,
                        show_progress=False)


def test_sweep_run_ids_never_collide_and_each_gamma_runs_once(tmp_path):
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.02)
    doc = sweep_mod.sweep(sc, [0.1, 0.1000001, 0.0, -0.0, 0.1], 1, tmp_path, workers=2,
                          show_progress=False)
    assert doc["total_runs"] == 3 and doc["gammas"] == [0.0, 0.1, 0.1000001]
    assert sorted(doc["per_gamma"]) == ["0.0", "0.1", "0.1000001"]
    names = sorted(p.name for p in (tmp_path / "runs").glob("*.json"))
    assert names == ["g0.0_s0.json", "g0.1000001_s0.json", "g0.1_s0.json"]


def test_forged_foreign_and_broken_run_files_are_never_aggregated(tmp_path):
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.02)
    sweep_mod.sweep(sc, [0.0], 1, tmp_path, workers=1, show_progress=False)
    runs = tmp_path / "runs"
    real = json.loads((runs / "g0.0_s0.json").read_text())
    forged = {**real, "summary": {**real["summary"], "mean_abs_v": 1e9}}
    (runs / "g0.0_s7.json").write_text(json.dumps({**forged, "seed": 7}))  # not in the sweep
    (runs / "g0.5_s0.json").write_text(json.dumps({**forged, "gamma": 0.5}))  # gamma not swept
    (runs / "g0.0_s2.json").write_text(json.dumps(forged))  # name does not match content
    (runs / "g0.0_s3.json").write_text("{not json")
    (runs / "g0.0_s4.json").write_text(json.dumps({"gamma": "zero", "seed": 4}))
    doc = sweep_mod.sweep(sc, [0.0], 1, tmp_path, workers=1, show_progress=False)
    assert doc["total_runs"] == 1 and len(doc["ignored_files"]) == 5, doc["ignored_files"]
    assert doc["per_gamma"]["0.0"]["mean_abs_v"]["mean"] == real["summary"]["mean_abs_v"]
    assert (tmp_path / "runs.csv").read_text().count("\n") == 2


@pytest.mark.parametrize("argv, word", [
    (["experiment", "spherical_free", "--gamma", "nan"], "gamma"),
    (["experiment", "spherical_free", "--gamma", "inf"], "gamma"),
    (["experiment", "spherical_free", "--gamma", "101"], "gamma"),
    (["experiment", "spherical_free", "--minutes", "-1"], "minutes"),
    (["experiment", "spherical_free", "--minutes", "nan"], "minutes"),
    (["experiment", "spherical_free", "--minutes", "inf"], "minutes"),
    (["experiment", "spherical_free", "--minutes", "0"], "minutes"),
    (["experiment", "spherical_free", "--seed", "-1"], "seed"),
    (["sweep", "spherical_free", "--gammas", "0", "nan"], "gamma"),
    (["sweep", "spherical_free", "--gammas", "0", "--seeds", "0"], "seeds"),
    (["sweep", "spherical_free", "--gammas", "0", "--minutes", "-2"], "minutes"),
    # (a MemoryError / OverflowError traceback: the record is allocated for the whole run)
    (["experiment", "spherical_free", "--minutes", "1e9"], "GiB of memory"),
    (["experiment", "spherical_free", "--minutes", "1e300"], "GiB of memory"),
    (["sweep", "spherical_free", "--gammas", "0", "--minutes", "1e9"], "GiB of memory"),
])
def test_bad_runner_and_sweep_input_is_one_clear_error_never_a_run(argv, word, capsys, tmp_path):
    from gso_experiments.cli import main
    assert main([*argv, "--out", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and word in err[0] and "Traceback" not in err[0], err
    assert not any(tmp_path.iterdir())


@pytest.mark.parametrize("text, word", [
    ("", "not a ROS parameter file"),
    ("- 1\n- 2\n", "not a ROS parameter file"),
    ("a: [unclosed\n", "not valid YAML"),
    # what the nodes' rcl cannot read (anchors: an RCLError traceback in the node, while
    # the runner ran the file; deep nesting: a RecursionError in both)
    ("/**/homeokinetic:\n  ros__parameters: &p {gamma: 0.5}\n/**/teacher:\n"
     "  ros__parameters: *p\n", "anchors and aliases"),
    ("a: " + "[" * 5000 + "]" * 5000 + "\n", "nested more than 64 levels"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/homeokinetic:\n  ros__parameters: {gama: 0.5}\n", "did you mean 'gamma'"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/homeokinetic:\n  ros__parameters: {gamma: fast}\n", "gamma"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical, arena_size: 1.0}\n",
     "arena_size"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/scenario:\n  ros__parameters: {durration: 60}\n", "durration"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/scenario:\n  ros__parameters: {teacher: motor_teacher}\n", "kind: motor_teacher"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/teacher:\n  ros__parameters: {kind: oracle}\n", "kind must be one of"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/teacher:\n  ros__parameters: {kind: motor_teacher, rule: [a]}\n",
     "unknown parameter 'rule'"),
    ("/**/sim_bridge:\n  ros__parameters: {robot: spherical}\n"
     "/**/scenario:\n  ros__parameters: {figure: [pretty]}\n", "figure must be a list"),
    ("/**/homeokinetc:\n  ros__parameters: {gamma: 0.5}\n", "unknown node"),
])
def test_a_bad_params_file_is_one_clear_error_not_a_run_with_defaults(tmp_path, text, word):
    path = tmp_path / "mine.yaml"
    path.write_text(text)
    with pytest.raises(ValueError, match=word):
        load_scenario(str(path))


def test_a_controller_size_that_is_not_the_robots_is_refused_by_the_runner(tmp_path):
    sc = load_scenario("spherical_free").with_overrides(minutes=0.01)
    sc.controller["n_sensors"] = 2
    with pytest.raises(ValueError, match="2 sensors"):
        run(sc)


def test_flat_spreads_lists_and_dicts_into_columns_and_drops_nothing():
    row = sweep_mod.flat({"v": 1.5, "share_per_axis": [0.2, 0.8], "per_window": [3, 4],
                          "counts": {"dwell_1": 7}, "none": None})
    assert row == {"v": 1.5, "share_axis1": 0.2, "share_axis2": 0.8, "per_window_1": 3,
                   "per_window_2": 4, "counts_dwell_1": 7, "none": None}


def test_the_2007_rewards_tell_fast_from_slow_and_spinning_from_straight():
    from gso_controller.guidance import RewardFunction
    speed, spin = RewardFunction("speed"), RewardFunction("spin")
    still, v4, v8 = np.zeros(3), np.array([4.0, 0, 0]), np.array([0, 8.0, 0])
    assert speed.reward(still, still) == pytest.approx(np.tanh(-1.0))
    assert speed.reward(v4, still) == 0.0  # neutral at the reference speed
    assert speed.reward(v8, still) == pytest.approx(np.tanh(1.0))
    assert spin.reward(v8, np.array([0, 0, -3.0])) == 0.0  # neutral at 3 rad/s, either way
    assert spin.reward(v8, still) == -1.0
    assert RewardFunction("speed", speed_reference=8.0).reward(v8, still) == 0.0


def test_the_reward_from_odometry_is_the_reward_from_world_velocities():
    """The teacher gets odometry (quaternion, body-frame twist) from a real rolling ball
    (Robot.odometry, what the bridge publishes); its reward equals the one computed from
    the world-frame velocities of Robot.ground_truth()."""
    from gso_controller.guidance import RewardFunction
    ball = make_robot("spherical", seed=3)
    rng = np.random.default_rng(0)
    checked = 0
    for k in range(600):
        ball.step(np.sin(0.01 * k * np.array([1.0, 1.7, 2.3])) + 0.1 * rng.normal(size=3))
        if k % 50:
            continue
        gt, odom = ball.ground_truth(), ball.odometry()
        np.testing.assert_allclose(gt.rotation @ np.array(odom[1]), gt.linear_velocity,
                                   atol=1e-12)
        for kind in ("speed", "spin"):
            fn = RewardFunction(kind, speed_reference=0.5, spin_reference=1.0)
            assert fn.reward_from_odometry(*odom) == pytest.approx(
                fn.reward(gt.linear_velocity, gt.angular_velocity), abs=1e-12)
        checked += 1
    assert checked == 12 and np.linalg.norm(ball.ground_truth().angular_velocity) > 0.1
    speed = RewardFunction("speed")
    for bad in [((1.0, 0, 0, 0), (np.nan, 0, 0), (0, 0, 0)),
                ((1.0, 0, 0, np.inf), (1.0, 0, 0), (0, 0, 0)),
                ((1.0, 0, 0, 0), (1.0, 0), (0, 0, 0)), ((1.0, 0, 0, 0), (1.0, 0, 0), "abc")]:
        with pytest.raises(ValueError, match="odometry"):
            speed.reward_from_odometry(*bad)
    # huge but finite numbers are not called non-finite (their sum overflows)
    assert speed.reward_from_odometry((1.0, 0, 0, 0), (1e308, 1e308, 0.0), (0, 0, 0)) == 1.0


def test_spin_share_counts_smoothed_turning_above_the_threshold():
    from gso_experiments.metrics import spin_share
    dt = 0.01
    w = np.zeros((6000, 3))
    w[3000:, 2] = -2.0  # turning at 2 rad/s in the second half
    share = spin_share(w, dt)
    assert 0.45 < share < 0.5  # the half, less the smoothing's rise time (~0.7 s)
    assert spin_share(w * 0.4, dt) == 0.0  # 0.8 rad/s: under the threshold


def test_the_reward_runs_report_windows_and_the_factor_the_controller_was_scaled_by():
    """The 2007 runs reward from the first step (as LpzRobots' main.cpp), report minutes
    0-5 and 5-30 and 5-min windows, and the mean reward factor rho = clip(1 - gamma tanh r,
    0.01, 2) over the run - computed by the teacher's own reward function from the
    recorded velocities."""
    from gso_controller.guidance import RewardFunction
    sc = load_scenario("spherical_reward_speed")
    assert sc.controller["guidance_start"] == 0.0 and sc.windows[:2] == (0.0, 300.0)
    res = run(sc.with_overrides(minutes=3, physics="ode" if ODE else "mujoco"))
    s = res.summary
    for tag in ("@0-0.5min", "@0.5-1min", "@0.5-3min"):
        assert s["mean_abs_v" + tag] > 0 and 0.01 <= s["reward_factor" + tag] <= 2.0, s
    rec, f = res.trajectory, RewardFunction("speed")
    r = f.rewards(f.measure_of_run(rec.linear_velocity, rec.angular_velocity,
                                   rec.angular_velocity_body))
    assert s["reward_factor"] == pytest.approx(float(np.mean(f.factor(r, 0.99))))
    assert s["mean_reward"] < 0  # (slower than the neutral 4 m/s: punished)


def test_the_axis_reward_is_the_same_per_step_and_over_a_record():
    from gso_controller.guidance import RewardFunction
    f = RewardFunction("axis", axis=2)
    rng = np.random.default_rng(0)
    w = rng.standard_normal((200, 3))
    per_step = [f.reward_from_odometry((1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), tuple(v))
                for v in w]
    batch = f.rewards(f.measure_of_run(np.zeros((200, 3)), w, w))
    assert np.array_equal(np.array(per_step), batch)
    assert set(batch) == {1.0, -1.0} and np.array_equal(batch == 1.0,
                                                        np.argmax(np.abs(w), 1) == 1)
    with pytest.raises(ValueError, match="axis must be 1, 2 or 3"):
        RewardFunction("axis", axis=4)


def test_a_control_learns_on_the_rewarded_runs_schedule_without_the_reward():
    """A reward sweep's control: no teacher, eps_C times the rewarded runs' mean factor
    per report window (their schedule); the schedule changes eps_C at its times."""
    from gso_experiments.sweep import control_scenario
    sc = load_scenario("spherical_reward_speed")
    per = {"reward_factor": {"mean": 1.3, "std": 0.1}}
    for a, b in zip(sc.windows, sc.windows[1:], strict=False):
        per[f"reward_factor@{a / 60:g}-{b / 60:g}min"] = {"mean": 1.0 + a / 3600, "std": 0}
    ctl = control_scenario(sc, {"per_gamma": {"0.99": per}}, 0.99)
    assert ctl.teacher == "none" and ctl.controller["gamma"] == 0.0
    assert ctl.eps_c_schedule[0] == (0.0, pytest.approx(0.1))
    assert ctl.eps_c_schedule[1] == (300.0, pytest.approx(0.1 * (1 + 300 / 3600)))
    assert ctl.fingerprint() != sc.fingerprint()
    short = dataclasses.replace(sc, teacher="none", teacher_params={}).with_overrides(
        minutes=2, physics="ode" if ODE else "mujoco")
    same = run(dataclasses.replace(short, eps_c_schedule=((0.0, 0.1),)))
    changed = run(dataclasses.replace(short, eps_c_schedule=((0.0, 0.1), (60.0, 0.5))))
    plain = run(short)
    assert np.array_equal(plain.trajectory.x, same.trajectory.x)
    k = int(60 / plain.trajectory.dt)
    assert np.array_equal(plain.trajectory.x[:k], changed.trajectory.x[:k])
    assert not np.array_equal(plain.trajectory.x[k:], changed.trajectory.x[k:])


@pytest.mark.light
def test_the_runners_first_guided_step_is_the_nodes_gate():
    """guidance.first_step (the runner) is the first k whose stamp k * period passes
    guidance.applies (the controller node), for starts on, between and near step
    boundaries, at 100 and 50 Hz; never with gamma 0."""
    from gso_controller import guidance
    rng = np.random.default_rng(5)
    starts = [0.0, 0.01, 2.005, 0.1 + 0.2, 1e-10, 299.999999999, *rng.uniform(0, 600, 50)]
    for period_ns in (10_000_000, 20_000_000):
        for start in starts:
            k = guidance.first_step(0.05, start, period_ns)
            assert guidance.applies(0.05, start, k * period_ns), (start, k)
            assert k == 0 or not guidance.applies(0.05, start, (k - 1) * period_ns), (start, k)
            assert guidance.first_step(0.0, start, period_ns) is None
            assert not guidance.applies(0.0, start, 10**15)
