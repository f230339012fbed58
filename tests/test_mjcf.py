"""Any MJCF file is a robot (`robot: mjcf`, `model:`): Gymnasium's six MuJoCo bodies from
the installed package, a body of our own with eight torque motors from nothing but a
params file, and models that cannot serve, each one line."""
from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from conftest import REPO

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario
from gso_sim_bridge.registry import make_robot

pytestmark = pytest.mark.light  # in-process, or one child process at a time
OWN = REPO / "tests" / "data" / "mjcf" / "quadruped8.xml"
GUESTS = ["ant", "half_cheetah", "hopper", "walker2d", "swimmer", "humanoid"]


@pytest.mark.parametrize("body", GUESTS)
def test_each_gymnasium_body_runs_as_a_guest_sized_by_its_model(body):
    sc = load_scenario(f"{body}_free").with_overrides(minutes=0.5)
    res = run(sc)
    s = res.summary
    robot = make_robot("mjcf", model=sc.bridge["model"])
    assert res.trajectory.x.shape[1] == robot.n and res.trajectory.y.shape[1] == robot.m
    assert s["controller_state_finite"] and s["mean_abs_y"] > 0.01, s
    assert s["distance_m"] > 0.0 and np.all(np.isfinite(res.trajectory.x)), s


def test_a_body_of_ones_own_runs_from_two_parameters_and_self_organizes(tmp_path):
    """Nothing but `robot: mjcf` and `model:`: 8 x 8 from the model; learning makes the
    motors move in time (motor_std) where the same controller frozen (eps 0) holds a
    posture."""
    mine = tmp_path / "mine.yaml"
    mine.write_text(f"/**/sim_bridge:\n  ros__parameters:\n    robot: mjcf\n"
                    f"    model: {OWN}\n")
    sc = load_scenario(str(mine)).with_overrides(minutes=2.0)
    learned = run(sc)
    frozen = run(type(sc)(**{**sc.__dict__, "controller": {**sc.controller, "eps_c": 0.0,
                                                           "eps_a": 0.0}}), record=False)
    assert learned.trajectory.x.shape[1] == 8 and learned.trajectory.y.shape[1] == 8
    assert learned.summary["controller_state_finite"]
    assert learned.summary["motor_std"] > 2 * frozen.summary["motor_std"], \
        (learned.summary["motor_std"], frozen.summary["motor_std"])


@pytest.mark.parametrize("xml, says", [
    ("<mujoco><worldbody><body><joint type='hinge' range='-1 1' limited='true'/>"
     "<geom size='.1'/></body></worldbody></mujoco>", "has no actuator"),
    ("<mujoco><worldbody><body><joint name='j' type='hinge'/><geom size='.1'/></body>"
     "</worldbody><actuator><motor joint='j'/></actuator></mujoco>", "joint j of actuator"),
    ("<mujoco><worldbody><body>", "cannot load the model"),
    ("", "cannot load the model"),
])
def test_a_model_that_cannot_serve_is_one_line(tmp_path, xml, says):
    bad = tmp_path / "bad.xml"
    bad.write_text(xml)
    with pytest.raises(ValueError, match=says) as err:
        make_robot("mjcf", model=str(bad))
    assert str(bad) in str(err.value) and "\n" not in str(err.value)
    mine = tmp_path / "mine.yaml"
    mine.write_text(f"/**/sim_bridge:\n  ros__parameters:\n    robot: mjcf\n    model: {bad}\n")
    res = subprocess.run([sys.executable, "-m", "gso_experiments", "experiment", str(mine),
                          "--minutes", "0.1", "--out", str(tmp_path / "out")],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode == 2 and says in res.stderr, res.stderr
    assert len(res.stderr.strip().splitlines()) == 1 and not (tmp_path / "out").exists()


@pytest.mark.parametrize("model, says", [
    ("", "needs a model"), ("nowhere.xml", "no such file"),
    ("nopackage_zz:a.xml", "no installed Python package"),
])
def test_a_model_that_is_not_there_is_one_line(model, says):
    with pytest.raises(ValueError, match=says):
        make_robot("mjcf", model=model)
    with pytest.raises(ValueError, match="runs on physics mujoco"):
        make_robot("mjcf", physics="ode", model=str(OWN))
