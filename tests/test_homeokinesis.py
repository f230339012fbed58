"""The homeokinetic core against the reference implementation and the spec."""
from __future__ import annotations

import json

import numpy as np
import pytest

from gso_controller.guidance import CrossMotorTeaching, SensorTargetRule
from gso_controller.homeokinesis import Homeokinetic, HomeokineticParams

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

CASES = ["open_sine", "closed_toy_2x2", "closed_toy_3x3", "motor_teach"]
MATRICES = ("C", "h", "A", "b", "S")


def replay(path, steps=None):
    d = np.load(path)
    meta = json.loads(str(d["meta"]))
    ctl = Homeokinetic(meta["n_sensors"], meta["n_motors"], HomeokineticParams(**meta["params"]))
    steps = steps or len(d["x"])
    worst = dict.fromkeys(("y", *MATRICES), 0.0)
    for k in range(steps):
        if d["teach_kind"][k] == 1:
            ctl.set_motor_teaching(d["teach"][k][: ctl.m])
        elif d["teach_kind"][k] == 2:
            ctl.set_sensor_teaching(d["teach"][k][: ctl.n])
        y = ctl.step(d["x"][k])
        worst["y"] = max(worst["y"], float(np.max(np.abs(y - d["y"][k]))))
        for name in MATRICES:
            diff = np.max(np.abs(getattr(ctl, name) - d[name][k]))
            worst[name] = max(worst[name], float(diff))
    return worst


@pytest.mark.parametrize("case", CASES)
def test_reference_trace_is_reproduced_to_round_off(reference_dir, case):
    worst = replay(reference_dir / f"{case}.npz", steps=600)
    assert max(worst.values()) <= 1e-9, worst


def test_motor_teach_trace_matches_over_its_full_length(reference_dir):
    # 2000 steps: teaching starts at step 200, so most of the guided part is checked
    worst = replay(reference_dir / "motor_teach.npz")
    assert max(worst.values()) <= 1e-9, worst


def closed_loop(ctl, steps, seed=0, noise=0.05, teacher=None, gain=0.9):
    """x_{t+1} = gain * y_t + noise; teacher(t, x, y_prev) -> callable applying guidance."""
    rng = np.random.default_rng(seed)
    x = noise * rng.uniform(-1, 1, ctl.n)
    y_prev = np.zeros(ctl.m)
    ys, xs = [], []
    for t in range(steps):
        if teacher is not None:
            teacher(ctl, t, x, y_prev)
        y = ctl.step(x)
        ys.append(y)
        xs.append(x)
        y_prev = y
        x = gain * np.resize(y, ctl.n) + noise * rng.uniform(-1, 1, ctl.n)
    return np.array(xs), np.array(ys)


def test_activity_emerges_from_rest_in_a_closed_loop():
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=0.0))
    _, ys = closed_loop(ctl, 4000, noise=0.05)
    early = np.sqrt(np.mean(ys[:200] ** 2))
    late = np.sqrt(np.mean(ys[-1000:] ** 2))
    assert early < 0.12  # noise level
    assert late > 0.4 and late > 4 * early, f"rms |y| {early:.3f} -> {late:.3f}: no activity"


def teaching_error(gamma, seed):
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=gamma))
    errs = []

    def teach(c, t, x, y_prev):
        target = np.full(2, 0.6 * np.sin(2 * np.pi * t / 200))
        c.set_motor_teaching(target)
        teach.target = target

    def run():
        rng = np.random.default_rng(seed)
        x = np.zeros(2)
        for t in range(6000):
            teach(ctl, t, x, None)
            y = ctl.step(x)
            if t >= 3000:
                errs.append(float(np.sum((teach.target - y) ** 2)))
            x = 0.9 * y + 0.05 * rng.uniform(-1, 1, 2)
    run()
    return np.mean(errs)


def test_motor_teaching_lowers_the_teaching_error():
    free = np.mean([teaching_error(0.0, s) for s in range(3)])
    taught = np.mean([teaching_error(0.1, s) for s in range(3)])
    assert taught < 0.5 * free, (free, taught)


def sensor_distance(gamma, seed):
    rule = SensorTargetRule((0.0, None))
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=gamma))

    def teach(c, t, x, y_prev):
        c.set_sensor_teaching(rule.target(x))
    xs, _ = closed_loop(ctl, 6000, seed=seed, teacher=teach)
    return np.mean(np.abs(xs[3000:, 0])), np.mean(np.abs(xs[3000:, 1]))


def test_sensor_teaching_drives_the_targeted_sensor_to_its_target():
    free = np.mean([sensor_distance(0.0, s)[0] for s in range(3)])
    taught = [sensor_distance(0.1, s) for s in range(3)]
    first = np.mean([t[0] for t in taught])
    assert first < 0.6 * free, (free, first)


def cross_correlation(gamma, seed):
    cross = CrossMotorTeaching((1, 0))
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=gamma))

    def teach(c, t, x, y_prev):
        c.set_motor_teaching(cross.target(y_prev))
    # a loop where each motor feeds its own sensor with opposite gains: without
    # guidance the two channels organise independently
    _, ys = closed_loop(ctl, 6000, seed=seed, teacher=teach)
    y1, y2 = ys[3001:, 0], ys[3000:-1, 1]
    return np.corrcoef(y1, y2)[0, 1]


def test_cross_motor_teaching_correlates_each_motor_with_the_other_previous():
    free = np.mean([cross_correlation(0.0, s) for s in range(4)])
    taught = np.mean([cross_correlation(0.3, s) for s in range(4)])
    assert taught > free + 0.2, (free, taught)


def controller_change(reward):
    ctl = Homeokinetic(2, 2, HomeokineticParams(gamma=0.5))
    rng = np.random.default_rng(3)
    x = np.zeros(2)
    for _ in range(300):
        x = 0.9 * ctl.step(x) + 0.05 * rng.uniform(-1, 1, 2)
    c0 = ctl.C.copy()
    for _ in range(300):
        if reward is not None:
            ctl.set_reward(reward)
        x = 0.9 * ctl.step(x) + 0.05 * rng.uniform(-1, 1, 2)
    return np.abs(ctl.C - c0).sum()


def test_positive_reward_slows_the_controller_change_and_punishment_speeds_it():
    none, good, bad = controller_change(None), controller_change(2.0), controller_change(-2.0)
    assert good < 0.8 * none, (good, none)
    assert bad > 1.1 * none, (bad, none)


def warmed(n=3, m=3, steps=50):
    ctl = Homeokinetic(n, m)
    closed_loop(ctl, steps)
    return ctl


@pytest.mark.parametrize("bad", [np.array([np.nan, 0, 0]), np.array([np.inf, 0, 0]),
                                 np.zeros(2), np.zeros(4), np.zeros((3, 1)), "abc"])
def test_bad_sensor_input_raises_and_leaves_state_bit_identical(bad):
    ctl = warmed()
    before = ctl.snapshot()["state"]
    with pytest.raises(ValueError):
        ctl.step(bad)
    assert np.array_equal(ctl.snapshot()["state"], before)
    assert ctl.counters.rejected_inputs == 1


@pytest.mark.parametrize("setter,bad", [("set_motor_teaching", [np.nan, 0, 0]),
                                        ("set_motor_teaching", [0, 0]),
                                        ("set_sensor_teaching", [0, np.inf, 0]),
                                        ("set_sensor_teaching", [0, 0, 0, 0]),
                                        ("set_reward", np.nan)])
def test_bad_teaching_raises_and_changes_nothing(setter, bad):
    ctl = warmed()
    before = ctl.snapshot()["state"]
    with pytest.raises(ValueError):
        getattr(ctl, setter)(bad)
    assert not ctl.teaching_pending
    assert np.array_equal(ctl.snapshot()["state"], before)


def test_every_array_form_of_the_same_numbers_gives_the_same_step():
    """The compiled step is called without numba's type checks: whatever a caller passes
    (list, ints, float32, a strided view, big-endian) must reach it as the contiguous
    float64 vector of the same numbers - same answer, same learned state."""
    x64 = np.array([0.25, -0.5, 0.75])
    strided = np.zeros(6)
    strided[::2] = x64
    forms = [x64, x64.tolist(), x64.astype(np.float32), strided[::2], x64.astype(">f8"),
             np.array([0.25, -0.5, 0.75], dtype=np.longdouble)]
    outcomes = []
    for form in forms:
        ctl = warmed()
        ctl.set_motor_teaching(form)
        outcomes.append([ctl.step(form)])
        ctl.set_sensor_teaching(form)
        outcomes[-1] += [ctl.step(form), ctl.snapshot()["state"]]
    for outcome in outcomes[1:]:
        for got, expected in zip(outcome, outcomes[0], strict=True):
            np.testing.assert_array_equal(got, expected)
    ctl = warmed()
    with pytest.raises(ValueError):
        ctl.step(np.array([1, 2, 3], dtype=np.int64)[:, None])  # (3, 1): not reinterpreted


def test_step_whose_update_is_non_finite_is_rejected_and_counted():
    ctl = warmed(2, 2)
    before = ctl.snapshot()["state"]
    y = ctl.step(np.array([1e200, -1e200]))  # finite input, overflowing update
    assert np.all(np.isfinite(y))
    assert ctl.counters.rejected_steps == 1
    assert np.array_equal(ctl.snapshot()["state"], before)
    ctl.step(np.array([0.1, 0.1]))  # and it carries on
    assert ctl.counters.rejected_steps == 1


def test_save_load_and_continue_gives_the_same_outputs_as_never_stopping(tmp_path):
    a = warmed(3, 3, 400)
    path = tmp_path / "state.npz"
    a.save(path)
    b = Homeokinetic.from_file(path)
    rng = np.random.default_rng(9)
    xs = 0.3 * rng.uniform(-1, 1, (300, 3))
    for x in xs:
        a.set_motor_teaching(-x)
        b.set_motor_teaching(-x)
        assert np.array_equal(a.step(x), b.step(x))
    for name in MATRICES:
        assert np.array_equal(getattr(a, name), getattr(b, name))


def test_loading_a_corrupt_or_mismatched_file_is_refused_and_state_kept(tmp_path):
    ctl = warmed()
    before = ctl.snapshot()["state"]
    broken = tmp_path / "broken.npz"
    broken.write_bytes(b"PK\x03\x04 not a zip")
    with pytest.raises(ValueError):
        ctl.load(broken)
    other = tmp_path / "other.npz"
    Homeokinetic(2, 2).save(other)
    with pytest.raises(ValueError, match="2x2"):
        ctl.load(other)
    with pytest.raises(FileNotFoundError):
        ctl.load(tmp_path / "missing.npz")
    assert np.array_equal(ctl.snapshot()["state"], before)


def test_gamma_change_takes_effect_at_the_next_step():
    a, b = warmed(), warmed()
    a.update_params(gamma=0.5)
    target = np.array([0.5, -0.5, 0.5])
    for c in (a, b):
        c.set_motor_teaching(target)
        c.step(np.full(3, 0.1))
    assert not np.array_equal(a.C, b.C)


@pytest.mark.parametrize("change", [{"gamma": -1.0}, {"eps_c": float("nan")}, {"gamma": "x"},
                                    {"eps_a": 99.0}, {"nope": 1.0}, {"extended_model": False},
                                    {"logarithmic": 1.0}])
def test_invalid_parameter_change_is_refused_and_nothing_changes(change):
    ctl = warmed()
    before = ctl.params
    with pytest.raises(ValueError):
        ctl.update_params(**change)
    assert ctl.params == before


def test_negative_gamma_is_rejected_with_reason():
    with pytest.raises(ValueError, match="gamma must be >= 0"):
        HomeokineticParams(gamma=-1.0)


def test_without_extended_model_causeaware_defaults_to_zero_and_s_is_kept():
    ctl = Homeokinetic(2, 2, HomeokineticParams(extended_model=False))
    assert ctl.params.causeaware == 0.0
    closed_loop(ctl, 200)
    assert np.array_equal(ctl.S, 0.05 * np.eye(2))


def test_step_no_learning_leaves_the_learned_matrices_alone():
    ctl = warmed()
    before = {k: getattr(ctl, k).copy() for k in MATRICES}
    for _ in range(20):
        ctl.step_no_learning(np.full(3, 0.2))
    for k in MATRICES:
        assert np.array_equal(getattr(ctl, k), before[k])


def test_errors_report_prediction_postdiction_and_teaching():
    ctl = warmed()
    ctl.set_motor_teaching(np.full(3, 0.5))
    ctl.step(np.full(3, 0.1))
    e = ctl.errors
    assert e.learned and e.prediction > 0 and e.postdiction > 0
    assert e.teaching is not None and e.teaching > 0
    ctl.step(np.full(3, 0.1))
    assert ctl.errors.teaching is None  # teaching was for one step only


def test_cross_motor_piece_permutes_signs_and_thresholds():
    cm = CrossMotorTeaching((1, 0), signs=(1.0, -1.0), threshold=0.1)
    np.testing.assert_array_equal(cm.target([0.5, 0.3]), [0.3, -0.5])
    np.testing.assert_array_equal(cm.target([0.5, 0.05]), [0.5, -0.5])  # weak source: own value
    with pytest.raises(ValueError):
        CrossMotorTeaching((0, 2))
    with pytest.raises(ValueError):
        cm.target([np.nan, 0])
    assert CrossMotorTeaching.swap_pairs(4).permutation == (1, 0, 3, 2)


def test_sensor_target_rule_keeps_or_fixes_components():
    rule = SensorTargetRule.parse(["0", "keep", "keep"])
    np.testing.assert_array_equal(rule.target([0.3, 0.4, -0.2]), [0.0, 0.4, -0.2])
    with pytest.raises(ValueError):
        SensorTargetRule.parse(["zero"])


def test_the_record_written_by_the_step_is_what_the_step_saw_and_did():
    """record_into: each step writes x, y and the motor target it used (NaN: none) - the
    in-process runner's record - and never past the buffer's end."""
    ctl = Homeokinetic(3, 2, HomeokineticParams(gamma=0.1))
    buf = np.full((5, 3 + 2 * 2), -7.0)
    ctl.record_into(buf)
    rng = np.random.default_rng(2)
    expected = []
    for k in range(8):  # 8 steps, 5 rows: the last 3 are not written anywhere
        x = rng.uniform(-1, 1, 3)
        if k % 2:
            ctl.set_motor_teaching([2.0, -0.3])  # clipped to 0.95 by the step
        elif k == 2:
            ctl.set_sensor_teaching([0.0, 0.1, 0.2])  # converted by the step
        y = ctl.step(x)
        target = ctl.last_motor_target
        expected.append(np.concatenate([x, y, target if target is not None else [np.nan] * 2]))
    np.testing.assert_array_equal(buf, np.array(expected[:5]))
    assert buf[1, 5] == 0.95 and np.isnan(buf[0, 5:]).all() and np.isfinite(buf[2, 5:]).all()
    ctl.record_into(None)
    before = buf.copy()
    ctl.step(np.zeros(3))
    np.testing.assert_array_equal(buf, before)
    for bad in (np.zeros((5, 6)), np.zeros((5, 7), dtype=np.float32), np.zeros((7, 5)).T,
                np.zeros(7), [[0.0] * 7]):
        with pytest.raises(ValueError, match="record buffer"):
            ctl.record_into(bad)
