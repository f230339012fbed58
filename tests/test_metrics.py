"""Behaviour measures on synthetic trajectories with known answers."""
from __future__ import annotations

import numpy as np
import pytest

from gso_experiments import metrics

pytestmark = pytest.mark.light  # in-process only (conftest: may run beside solo tests)

DT = 0.01


def test_major_axis_follows_the_fastest_body_axis_after_smoothing():
    w = np.zeros((3000, 3))
    w[:1000, 0] = 5.0  # rolls about axis 1 for 10 s
    w[1000:2000, 2] = -4.0  # then about axis 3 (sign does not matter)
    w[2000:, :] = 0.2  # then hardly rotates
    axes = metrics.major_axis(w, DT)
    assert np.all(axes[300:1000] == 0)
    assert np.all(axes[1300:2000] == 2)
    assert np.all(axes[2600:] == -1)  # below MIN_ROTATION: not rolling
    shares = metrics.axis_shares(axes)
    assert shares["axis_changes"] == 1
    assert shares["share_per_axis"][1] == 0.0
    assert shares["share_per_axis"][0] == pytest.approx(0.5, abs=0.02)
    assert shares["rotating_fraction"] < 0.9


def test_smoothing_suppresses_brief_flicker():
    w = np.zeros((2000, 3))
    w[:, 0] = 3.0
    w[1000:1010, 1] = 10.0  # a 0.1 s blip about axis 2
    assert metrics.axis_shares(metrics.major_axis(w, DT))["axis_changes"] == 0


def test_box_count_counts_distinct_cells():
    xy = np.array([[0.1, 0.1], [0.9, 0.2], [1.1, 0.1], [1.5, 1.5], [-0.5, 0.2], [0.2, 0.3]])
    assert metrics.box_count(xy, cell=1.0) == 4  # (0,0) (1,0) (1,1) (-1,0)
    line = np.stack([np.linspace(0, 9.99, 1000), np.zeros(1000)], axis=1)
    assert metrics.box_count(line, cell=1.0) == 10
    assert metrics.box_count(np.zeros((0, 2))) == 0


def test_box_count_equals_the_plain_count_of_distinct_cells_on_random_walks():
    rng = np.random.default_rng(5)
    for scale in (0.01, 0.1, 1.0):  # slow walks (long stays in a cell) to jumping ones
        xy = np.cumsum(rng.normal(scale=scale, size=(5000, 2)), axis=0)
        xy[2000:2100] = xy[0]  # back to the start: a cell visited again, not counted twice
        for cell in (0.5, 1.0, 2.0):
            plain = len({(int(np.floor(a / cell)), int(np.floor(b / cell))) for a, b in xy})
            assert metrics.box_count(xy, cell) == plain
    assert metrics.box_count(np.array([[0.2, 0.3]])) == 1


def test_box_count_per_window_averages_windows():
    # 2 windows of 60 s: the first stays in one cell, the second crosses 5 cells
    still = np.zeros((6000, 2))
    moving = np.stack([np.linspace(0, 4.99, 6000), np.zeros(6000)], axis=1)
    xy = np.concatenate([still, moving])
    assert metrics.box_count_per_window(xy, DT, window=60.0) == pytest.approx(3.0)


def test_mean_speeds_use_horizontal_speed_and_absolute_turning():
    v = np.array([[3.0, 4.0, 9.0], [0.0, 0.0, 0.0]])
    w = np.array([[0.0, 0.0, -2.0], [5.0, 0.0, 2.0]])
    out = metrics.mean_speeds(v, w)
    assert out["mean_abs_v"] == pytest.approx(2.5)
    assert out["mean_abs_omega_z"] == pytest.approx(2.0)


def test_teaching_error_ignores_steps_without_target():
    targets = np.array([[1.0, 1.0], [np.nan, np.nan], [0.0, 0.0]])
    outputs = np.array([[0.0, 1.0], [5.0, 5.0], [0.0, 2.0]])
    assert metrics.teaching_error(targets, outputs) == pytest.approx(2.5)
    assert metrics.teaching_error(np.full((2, 2), np.nan), outputs[:2]) is None


def test_behaviour_changes_count_axes_that_last_not_flicker():
    from gso_experiments.metrics import behaviour_changes
    dt = 0.01
    # axis 0 for 10 s, a 1 s transition flickering 0/1 every 0.1 s, axis 1 for 10 s
    flicker = np.tile(np.repeat([0, 1], 10), 5)
    axes = np.r_[np.zeros(1000, int), flicker, np.ones(1000, int)]
    assert np.count_nonzero(np.diff(axes)) == 9  # the raw argmax: 9 "changes"
    assert behaviour_changes(axes, dt, 2.0) == 1  # one change of behaviour
    assert behaviour_changes(axes, dt, 0.05) == 9  # a dwell shorter than the flicker
    # a short excursion to axis 2 (1 s) and back is no change at a 2 s dwell
    blip = np.r_[np.zeros(500, int), np.full(100, 2), np.zeros(500, int)]
    assert behaviour_changes(blip, dt, 2.0) == 0 and behaviour_changes(blip, dt, 0.5) == 2
    # not rolling (-1) between two long runs of the same axis: no change; of two axes: one
    gap = np.r_[np.zeros(300, int), np.full(300, -1), np.zeros(300, int), np.ones(300, int)]
    assert behaviour_changes(gap, dt, 2.0) == 1
    assert behaviour_changes(np.full(100, -1), dt) == 0


def test_coverage_sensitivity_counts_cells_for_each_size_and_window():
    from gso_experiments.metrics import coverage_sensitivity
    dt = 0.1
    t = np.arange(0, 120, dt)  # 120 s along x at 1 m/s, y fixed inside one cell row
    xy = np.column_stack([0.05 + t, np.full_like(t, 0.3)])
    cov = coverage_sensitivity(xy, dt)
    assert cov["cell1m_whole"] == 120 and cov["cell2m_whole"] == 60
    assert cov["cell0.5m_whole"] == 240
    assert cov["cell1m_win60s"] == 60 and cov["cell1m_win30s"] == 30
    assert cov["cell1m_win300s"] == 120  # a window longer than the run: the whole run
    standing = coverage_sensitivity(np.zeros((1200, 2)) + 0.5, dt)
    assert set(standing.values()) == {1.0}
