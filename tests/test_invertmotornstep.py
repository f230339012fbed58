"""The second controller, InvertMotorNStep, against LpzRobots' own: traces recorded from
it (tests/data/invertmotornstep/README.md) reproduced to round-off; its reward and
teaching as LpzRobots applies them."""
from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import REPO

from gso_controller.homeokinesis import (
    InvertMotorNStep,
    InvertMotorNStepParams,
    make_controller,
)

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

TRACES = REPO / "tests" / "data" / "invertmotornstep"
CASES = ["open_sine_reward", "closed_2x2_sd", "closed_3x3_plain", "motor_teach_2x2",
         "sensor_teach_3x3"]


def replay(case: str) -> dict[str, float]:
    d = np.load(TRACES / f"{case}.npz")
    meta = json.loads(str(d["meta"]))
    lp = meta["lpzrobots_params"]
    ctl = InvertMotorNStep(meta["n_sensors"], meta["n_motors"], InvertMotorNStepParams(
        eps_c=lp["epsC"], eps_a=lp["epsA"], gamma=lp["teacher"], root_error=int(lp["rootE"]),
        log_error=int(lp["logaE"]), use_sd=meta["use_sd"]))
    names = ("C", "h", "A", "b") + (("SD",) if meta["use_sd"] else ())
    worst = dict.fromkeys(("y", *names), 0.0)
    for k in range(meta["steps"]):
        if d["teach_kind"][k] == 1:
            ctl.set_motor_teaching(d["teach"][k][:ctl.m])
        elif d["teach_kind"][k] == 2:
            ctl.set_sensor_teaching(d["teach"][k][:ctl.n])
        if not np.isnan(d["reward"][k]):
            ctl.set_reward(d["reward"][k])
        y = ctl.step(d["x"][k])
        worst["y"] = max(worst["y"], float(np.max(np.abs(y - d["y"][k]))))
        for name in names:
            worst[name] = max(worst[name],
                              float(np.max(np.abs(getattr(ctl, name) - d[name][k]))))
    return worst


@pytest.mark.parametrize("case", CASES)
def test_lpzrobots_trace_is_reproduced_to_round_off_over_its_whole_length(case):
    worst = replay(case)
    assert max(worst.values()) <= 1e-9, worst


def test_the_traces_exercise_learning_reward_and_teaching():
    """(A trace in which nothing changed would prove nothing.)"""
    for case in CASES:
        d = np.load(TRACES / f"{case}.npz")
        assert np.ptp(d["C"][:, 0, 0]) > 0.05 and np.ptp(d["A"][:, 0, 0]) > 0.01, case
    assert np.isfinite(np.load(TRACES / "open_sine_reward.npz")["reward"]).sum() > 500


def test_without_a_reward_the_first_learning_step_leaves_c_and_h_as_lpzrobots_does():
    ctl = make_controller("invertmotornstep", 2, 2, {"eps_c": 0.5})
    rng = np.random.default_rng(0)
    for _ in range(51):
        ctl.step(rng.uniform(-0.3, 0.3, 2))
    c, h = ctl.C.copy(), ctl.h.copy()
    ctl.step(rng.uniform(-0.3, 0.3, 2))  # the first learning step (t = 51)
    assert np.array_equal(ctl.C, c) and np.array_equal(ctl.h, h)
    ctl.step(rng.uniform(-0.3, 0.3, 2))
    assert not np.array_equal(ctl.C, c)


def test_reward_scales_the_controller_update_not_the_model():
    def run(reward, steps):
        ctl = make_controller("invertmotornstep", 2, 2, {"gamma": 0.99})
        rng = np.random.default_rng(3)
        for _ in range(steps):
            ctl.set_reward(reward)
            ctl.step(rng.uniform(-0.3, 0.3, 2))
        return ctl
    for steps in (52, 120):  # the first learning step, and on
        neutral, rewarded, punished = run(0.0, steps), run(5.0, steps), run(-5.0, steps)
        change = {k: np.abs(c.C - np.eye(2)).sum() for k, c in
                  (("0", neutral), ("+", rewarded), ("-", punished))}
        assert change["+"] < change["0"] < change["-"], change  # reward slows, punishment
    # the first learning step's model update is the same (later ones differ through y)
    first = [run(r, 52) for r in (0.0, 5.0, -5.0)]
    assert all(np.array_equal(first[0].A, c.A) for c in first[1:])


def test_state_file_round_trip_keeps_the_kind_and_continues_exactly(tmp_path):
    from gso_controller.homeokinesis import Controller
    a = make_controller("invertmotornstep", 3, 3, {"root_error": 3})
    rng = np.random.default_rng(1)
    xs = rng.uniform(-0.4, 0.4, (200, 3))
    for x in xs[:120]:
        a.step(x)
    a.save(tmp_path / "imn.npz")
    b = Controller.from_file(tmp_path / "imn.npz")
    assert isinstance(b, InvertMotorNStep) and b.params.root_error == 3
    for x in xs[120:]:
        assert np.array_equal(a.step(x), b.step(x))
    sox = make_controller("homeokinetic", 3, 3)
    with pytest.raises(ValueError, match="invertmotornstep"):
        sox.load(tmp_path / "imn.npz")


def test_unknown_controller_and_bad_parameters_are_refused_with_reason():
    with pytest.raises(ValueError, match="controller must be one of"):
        make_controller("pid", 2, 2)
    with pytest.raises(ValueError, match="root_error must be <= 3"):
        make_controller("invertmotornstep", 2, 2, {"root_error": 4})
