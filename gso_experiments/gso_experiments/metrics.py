"""Behaviour measures (robots-and-experiments.md), each defined once here.

Definitions, fixed for all gamma:
- Major axis of rotation (SPHERICAL): the body-frame angular velocity
  |w_i| of each internal axis is smoothed by an exponential moving average
  with time constant MAJOR_AXIS_TAU = 1 s; at each sample the major axis is
  argmax_i of the smoothed values if that maximum is at least
  MIN_ROTATION = 1 rad/s (rolling at ~0.5 m/s), otherwise "none" (not rolling).
  share_i = time with major axis i / time with any major axis; axis_changes = number
  of switches of that raw argmax between different axes (periods of "none" in
  between do not count as a change by themselves). It flickers between two axes of
  similar size during a transition, so the count of behaviour changes uses a
  dwell rule: an axis becomes the behaviour once it has been the major axis for at
  least T_DWELL = 2 s without interruption (samples of "none" are skipped, as for
  the shares); a behaviour change is a new behaviour different from the last one.
  The first behaviour is not a change. behaviour_changes uses T_DWELL;
  behaviour_changes_by_dwell gives the count for DWELL_SENSITIVITY (0.5, 1, 2, 5 s).
- Area coverage (TwoWheeled): box counting with square cells of COVERAGE_CELL =
  1.0 m (about one robot diameter): the number of cells the body position visits.
  Reported relative to the mean of the gamma = 0 runs by the sweep. Over a whole
  20-min run in our 10 x 10 m arena the count saturates (even the gamma = 0 robot
  visits most cells), so `coverage_per_window` also counts the cells visited in
  each COVERAGE_WINDOW = 60 s window and averages over the windows.
  coverage_sensitivity gives both counts for the cell sizes COVERAGE_CELLS
  (0.5, 1, 2 m) and the windows COVERAGE_WINDOWS (30 s, 60 s, 300 s, whole run), so
  a reader can see whether a trend is the measure's or the robot's.
- <|v|>: mean horizontal speed of the body, m/s; <|w_z|>: mean absolute turning
  speed about the vertical (world z) axis, rad/s.
- Spin share: the share of time in spinning or curved motion, |w_z| (world
  vertical) smoothed like the major axis (EMA, MAJOR_AXIS_TAU = 1 s) and at least
  SPIN_THRESHOLD = 1 rad/s (a full turn in about 6 s). The 2007 spin reward is neutral
  at 3 rad/s.
- E_G: mean over the guided samples of ||y_G(t) - y(t)||^2, with y_G the motor
  target given for step t and y(t) the output of that step.
"""

from __future__ import annotations

import math

import numba
import numpy as np

MAJOR_AXIS_TAU = 1.0  # s
MIN_ROTATION = 1.0  # rad/s
T_DWELL = 2.0  # s
DWELL_SENSITIVITY = (0.5, 1.0, 2.0, 5.0)  # s
COVERAGE_CELL = 1.0  # m
COVERAGE_WINDOW = 60.0  # s
COVERAGE_CELLS = (0.5, 1.0, 2.0)  # m, sensitivity only
COVERAGE_WINDOWS = (30.0, 60.0, 300.0, None)  # s (None: the whole run), sensitivity only
SPIN_THRESHOLD = 1.0  # rad/s


def smoothed(values: np.ndarray, dt: float, tau: float) -> np.ndarray:
    """Exponential moving average along axis 0 of a (T, d) array, time constant tau."""
    return _ema(np.ascontiguousarray(values, dtype=np.float64), 1.0 - math.exp(-dt / tau))


@numba.njit(cache=True)
def _ema(values, a):
    out = np.empty_like(values)
    acc = np.zeros(values.shape[1])
    for k in range(values.shape[0]):
        for j in range(values.shape[1]):
            acc[j] += a * (values[k, j] - acc[j])
            out[k, j] = acc[j]
    return out


def major_axis(angular_velocity_body: np.ndarray, dt: float) -> np.ndarray:
    """Major axis index per sample (0, 1, 2) or -1 when not rotating."""
    s = smoothed(np.abs(angular_velocity_body), dt, MAJOR_AXIS_TAU)
    axis = np.argmax(s, axis=1)
    return np.where(s.max(axis=1) >= MIN_ROTATION, axis, -1)


def axis_shares(axes: np.ndarray, n_axes: int = 3) -> dict:
    valid = axes[axes >= 0]
    shares = [float(np.mean(valid == i)) if len(valid) else 0.0 for i in range(n_axes)]
    changes = int(np.count_nonzero(np.diff(valid) != 0)) if len(valid) > 1 else 0
    return {"share_per_axis": shares, "axis_changes": changes,
            "rotating_fraction": float(len(valid) / max(len(axes), 1))}


def behaviour_changes(axes: np.ndarray, dt: float, t_dwell: float = T_DWELL) -> int:
    """Changes of the major axis that last (see the module docstring): runs of one
    axis (none-samples skipped) of at least t_dwell confirm that axis; count the
    confirmed axes that differ from the one before."""
    valid = np.asarray(axes)[np.asarray(axes) >= 0]
    if len(valid) == 0:
        return 0
    starts = np.r_[0, np.flatnonzero(np.diff(valid)) + 1]
    lengths = np.diff(np.r_[starts, len(valid)])
    confirmed = valid[starts[lengths * dt >= t_dwell - 1e-9]]
    return int(np.count_nonzero(np.diff(confirmed))) if len(confirmed) > 1 else 0


def behaviour_measures(axes: np.ndarray, dt: float) -> dict:
    return {"behaviour_changes": behaviour_changes(axes, dt),
            "behaviour_changes_by_dwell": {f"{d:g}s": behaviour_changes(axes, dt, d)
                                           for d in DWELL_SENSITIVITY}}


def box_count(xy: np.ndarray, cell: float = COVERAGE_CELL) -> int:
    """Number of distinct cells of size `cell` visited by the (x, y) trajectory."""
    if len(xy) == 0:
        return 0
    cells = np.floor(np.asarray(xy) / cell).astype(np.int64)
    # a trajectory stays in a cell for many samples: drop the repeats first (the set of
    # cells is the same), then sort what is left - a few hundred rows instead of all
    moved = np.empty(len(cells), dtype=bool)
    moved[0] = True
    cx, cy = cells[:, 0], cells[:, 1]
    np.logical_or(cx[1:] != cx[:-1], cy[1:] != cy[:-1], out=moved[1:])
    return int(len(np.unique(cells[moved], axis=0)))


def box_count_per_window(xy: np.ndarray, dt: float, window: float = COVERAGE_WINDOW,
                         cell: float = COVERAGE_CELL) -> float:
    """Mean over consecutive windows of `window` s of the cells visited in each."""
    k = max(1, int(round(window / dt)))
    counts = [box_count(xy[i:i + k], cell) for i in range(0, len(xy) - k + 1, k)]
    return float(np.mean(counts)) if counts else float(box_count(xy, cell))


def coverage_sensitivity(xy: np.ndarray, dt: float) -> dict:
    """Cells visited per window, mean over windows, for every cell size and window of
    COVERAGE_CELLS x COVERAGE_WINDOWS: keys 'cell1m_win60s', 'cell0.5m_whole', ..."""
    out = {}
    for cell in COVERAGE_CELLS:
        for window in COVERAGE_WINDOWS:
            key = f"cell{cell:g}m_" + ("whole" if window is None else f"win{window:g}s")
            out[key] = float(box_count(xy, cell)) if window is None else \
                box_count_per_window(xy, dt, window, cell)
    return out


def spin_share(angular_velocity_world: np.ndarray, dt: float,
               threshold: float = SPIN_THRESHOLD) -> float:
    """Share of samples whose smoothed |w_z| is at least `threshold` rad/s."""
    if len(angular_velocity_world) == 0:
        return 0.0
    s = smoothed(np.abs(angular_velocity_world[:, 2:3]), dt, MAJOR_AXIS_TAU)[:, 0]
    return float(np.mean(s >= threshold))


def mean_speeds(linear_velocity_world: np.ndarray, angular_velocity_world: np.ndarray) -> dict:
    return {"mean_abs_v": float(np.mean(np.linalg.norm(linear_velocity_world[:, :2], axis=1))),
            "mean_abs_omega_z": float(np.mean(np.abs(angular_velocity_world[:, 2])))}


def teaching_error(targets: np.ndarray, outputs: np.ndarray) -> float | None:
    """E_G over samples where a target exists (rows of NaN: no target)."""
    mask = np.all(np.isfinite(targets), axis=1)
    if not mask.any():
        return None
    return float(np.mean(np.sum((targets[mask] - outputs[mask]) ** 2, axis=1)))


def pair_correlation(y: np.ndarray, permutation, signs) -> float:
    """Mean over the motors i that another motor teaches (permutation[i] != i) of the
    correlation of y_i with signs[i] * y_permutation[i] over time: 1 when every motor
    follows its teacher as cross-motor teaching asks, 0 when they are unrelated, nan with
    no such motor or a motor that does not move."""
    pairs = [(i, int(p), float(sg)) for i, (p, sg) in enumerate(zip(permutation, signs,
                                                                     strict=True)) if p != i]
    if not pairs or len(y) < 2:
        return math.nan
    values = []
    for i, p, sg in pairs:
        a, b = y[:, i], sg * y[:, p]
        sa, sb = a.std(), b.std()
        values.append(float(np.mean((a - a.mean()) * (b - b.mean())) / (sa * sb))
                      if sa > 0 and sb > 0 else math.nan)
    return float(np.mean(values))
