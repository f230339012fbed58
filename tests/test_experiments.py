"""Scenarios, the in-process runner and sweeps that lose nothing."""
from __future__ import annotations

import json

import numpy as np
import pytest

from gso_experiments import sweep as sweep_mod
from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario, scenario_names


def test_every_scenario_of_params_loads_with_its_teacher():
    names = scenario_names()
    for expected in ("spherical_free", "spherical_distal", "spherical_reward",
                     "twowheeled_motor_teaching", "twowheeled_cross_motor"):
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


@pytest.mark.parametrize("name", ["spherical_free", "spherical_distal", "spherical_reward",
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
    sc = load_scenario("twowheeled_cross_motor").with_overrides(minutes=0.05)
    sweep_mod.sweep(sc, [0.0], 1, tmp_path, workers=1, show_progress=False)
    with pytest.raises(ValueError, match="another --out"):
        sweep_mod.sweep(sc.with_overrides(minutes=0.1), [0.0], 1, tmp_path, workers=1,
                        show_progress=False)
