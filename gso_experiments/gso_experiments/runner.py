"""The in-process runner: a scenario without ROS, far faster than real time.

It calls the same core objects in the same order, with the same inputs, as
the nodes do in lock-step: the bridge publishes x_k (and odometry) at stamp
k; the teacher (the same `teachers.Teacher` object the teacher node wraps)
turns the step's input - stamp k, x_k, y_(k-1), odometry - into the teaching
stamped k; the controller applies it (`teachers.apply_teaching`) if gamma > 0
and t_k >= guidance_start, steps, and answers y_k; the bridge applies y_k and
steps the physics to x_(k+1).
"""

from __future__ import annotations

import dataclasses
import functools
import math
import os
import time
from dataclasses import dataclass, field

import numba
import numpy as np

from gso_controller import controller_params, guidance
from gso_controller.homeokinesis import make_controller
from gso_controller.teachers import Odometry, StepInput, make_teacher, teaching_setter
from gso_sim_bridge.registry import robot_from_params

from . import metrics
from .scenario import Scenario


@dataclass
class Trajectory:
    """Per-step record of a run (float32 for the bulk, to keep sweeps light)."""

    dt: float
    x: np.ndarray  # (T, n) sensors given to the controller at step k
    y: np.ndarray  # (T, m) its answer
    target: np.ndarray  # (T, m) motor target applied at step k (NaN: none)
    position: np.ndarray  # (T, 3) body position at step k
    linear_velocity: np.ndarray  # (T, 3) world
    angular_velocity: np.ndarray  # (T, 3) world
    angular_velocity_body: np.ndarray  # (T, 3)

    @property
    def time(self) -> np.ndarray:
        return np.arange(len(self.x)) * self.dt


@dataclass
class RunResult:
    scenario: str
    gamma: float
    seed: int
    minutes: float
    summary: dict
    trajectory: Trajectory | None = None
    wall_seconds: float = 0.0
    counters: dict = field(default_factory=dict)


class Episode:
    """One run of a scenario, in-process: its robot, controller and teacher, and the step
    protocol the lock-step nodes follow (see the module docstring). advance(n) runs the
    next n control steps; the state carries over between calls (a soak runs hours in
    pieces)."""

    def __init__(self, scenario: Scenario):
        self.robot = robot = robot_from_params(scenario.bridge)
        sizes = (scenario.controller.get("n_sensors") or robot.n,
                 scenario.controller.get("n_motors") or robot.m)
        if sizes != (robot.n, robot.m):
            raise ValueError(f"{scenario.name}: the controller is set to {sizes[0]} sensors x "
                             f"{sizes[1]} motors, the robot has {robot.n} x {robot.m}")
        self.x = robot.reset()  # as the bridge does after building the robot
        kind = scenario.controller.get("controller", controller_params.CONTROLLER.default)
        self.ctl = make_controller(kind, robot.n, robot.m, scenario.controller)
        self.teacher = make_teacher(scenario.teacher, scenario.teacher_params)  # (None: none)
        self.period_ns = round(robot.control_period * 1e9)  # the bridge stamps k * this
        # the first step guidance applies at: the controller node's rule (guidance.applies)
        self.teach_from = None if self.teacher is None else guidance.first_step(
            self.ctl.params.gamma, scenario.controller.get("guidance_start", 0.0),
            self.period_ns)
        self.k = 0  # the next step
        self.y_prev = None  # y(k-1)

    def advance(self, steps: int, body_record=None, progress=None, total=None) -> None:
        """The next `steps` control steps. body_record: a flat (steps, 18) float64 array
        whose row i receives the body state at the i-th of these steps (position, free
        joint velocity, rotation matrix: copied from the engine's arrays as they are);
        progress(k, total) every 1000 steps."""
        # Per step, the fewest Python-level numpy operations (this loop is the sweeps' cost
        # beside the physics, and every call between two physics steps also slows the
        # physics through the caches): the controller's step writes x, y and its motor
        # target into its record itself (Homeokinetic.record_into); the body state is
        # copied by one compiled call.
        robot, ctl, teacher, period_ns = self.robot, self.ctl, self.teacher, self.period_ns
        x, y_prev = self.x, self.y_prev
        wants_odometry = teacher is not None and teacher.listens == "odom"
        teach_from = self.teach_from if self.teach_from is not None else self.k + steps
        if self.teach_from is not None:
            teach, apply = teacher.teach, teaching_setter(ctl, teacher.produces)
        if body_record is not None:
            xpos, _, xmat, qvel = robot.body_views  # (checked by the robot)
            copy_body = _body_copier()
        k0 = self.k
        for k in range(k0, k0 + steps):
            if body_record is not None:
                copy_body(body_record, k - k0, xpos, qvel, xmat)
            if k >= teach_from:
                # the bridge publishes the same Robot.odometry() numbers (nav_msgs/Odometry)
                value = teach(StepInput(k * period_ns, x, y_prev,
                                        Odometry(*robot.odometry()) if wants_odometry
                                        else None))
                if value is not None:
                    apply(value)
            y = ctl.step(x)
            x = robot.step(y)
            y_prev = y
            if progress is not None and k % 1000 == 0:
                progress(k, total or self.k + steps)
        self.k += steps
        self.x, self.y_prev = x, y_prev


def record_bytes(scenario: Scenario, n: int | None = None, m: int | None = None) -> int:
    """Memory a run's record takes at its peak (the float64 arrays the steps write, the
    float32 copies kept): a lower bound where the sizes are not known yet (1 x 1)."""
    from gso_sim_bridge.robots import BRIDGE_DEFAULTS
    period = float({**BRIDGE_DEFAULTS, **scenario.bridge}["control_period"])
    n = n or scenario.controller.get("n_sensors") or 1
    m = m or scenario.controller.get("n_motors") or 1
    steps = scenario.duration / period
    return int(steps * (8 * (18 + n + 2 * m) + 4 * (n + 2 * m + 12) + 24))


def check_record_fits(scenario: Scenario, n: int | None = None, m: int | None = None) -> None:
    """ValueError, before anything is allocated, for a run whose record cannot fit in this
    machine's memory (`--minutes 1e9` ended in a MemoryError traceback after 0.5 s)."""
    need = record_bytes(scenario, n, m)
    try:
        have = os.sysconf("SC_PHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return
    if need > 0.8 * have:
        raise ValueError(f"{scenario.duration / 60:g} simulated minutes: the run's record "
                         f"would need {need / 2**30:.3g} GiB of memory, this machine has "
                         f"{have / 2**30:.1f} GiB")


def run(scenario: Scenario, record: bool = True, progress=None,
        dtype=np.float32) -> RunResult:
    """Run a scenario in-process. progress(k, total) is called every 1000 steps;
    dtype of the record: float32 keeps sweeps light, float64 keeps every bit."""
    wall0 = time.perf_counter()
    check_record_fits(scenario)  # (before the robot is built)
    episode = Episode(scenario)
    robot, ctl = episode.robot, episode.ctl
    period, n, m = robot.control_period, robot.n, robot.m
    check_record_fits(scenario, n, m)
    steps = int(round(scenario.duration / period))
    body_state = np.empty((steps, 18))  # position (3), free joint velocity (6), rotation (9)
    trace = np.empty((steps, n + 2 * m))  # x, y, motor target: written by the step itself
    ctl.record_into(trace)
    # in pieces where eps_c changes on a schedule (a control run), else in one
    starts = [(min(int(round(t / period)), steps), e) for t, e in scenario.eps_c_schedule]
    bounds = [k for k, _ in starts if 0 < k < steps]
    for a, b in zip([0, *bounds], [*bounds, steps], strict=True):
        for k, eps in starts:
            if k == a:
                ctl.update_params(eps_c=eps)
        episode.advance(b - a, body_state[a:b].reshape(-1), progress, steps)
    ctl.record_into(None)
    pos, vel, rot = body_state[:, 0:3], body_state[:, 3:9], body_state[:, 9:18]
    omega_body = vel[:, 3:6]
    omega_world = np.matmul(rot.reshape(-1, 3, 3), omega_body[:, :, None])[:, :, 0]
    rec = Trajectory(period, trace[:, :n].astype(dtype), trace[:, n:n + m].astype(dtype),
                     trace[:, n + m:].astype(dtype), pos.astype(dtype),
                     vel[:, 0:3].astype(dtype), omega_world.astype(dtype),
                     omega_body.astype(dtype))
    del pos, vel, rot, body_state, trace
    summary = summarize(scenario, rec, robot.measures)
    summary["controller_state_finite"] = bool(np.all(np.isfinite(ctl.snapshot()["state"])))
    return RunResult(scenario=scenario.name, gamma=ctl.params.gamma,
                     seed=int(scenario.bridge.get("seed", 0)),
                     minutes=scenario.duration / 60.0, summary=summary,
                     trajectory=rec if record else None,
                     wall_seconds=time.perf_counter() - wall0,
                     counters={"rejected_steps": ctl.counters.rejected_steps,
                               "steps": ctl.counters.steps})


@numba.njit(cache=True)
def _copy_body(out, row, xpos, qvel, xmat):
    """Row `row` of the flat (T, 18) body record = xpos, qvel, xmat."""
    o = row * 18
    for i in range(3):
        out[o + i] = xpos[i]
    for i in range(6):
        out[o + 3 + i] = qvel[i]
    for i in range(9):
        out[o + 9 + i] = xmat[i]


@functools.cache
def _body_copier():
    """_copy_body, called without numba's type dispatch (it costs as much as the copy):
    for the robot's body views (checked when it is built) and the record made for them."""
    vec = numba.float64[::1]
    return _copy_body.compile((vec, numba.intp, vec, vec, vec))


WINDOW_MEASURES = ("mean_abs_v", "mean_abs_omega_z", "spin_share", "behaviour_changes",
                   "reward_factor")


def window_tag(a: float, b: float) -> str:
    """The suffix of a measure over [a, b) s in a summary: `@<a>-<b>min`."""
    return f"@{a / 60:g}-{b / 60:g}min"


def _window(scenario: Scenario, rec: Trajectory, measures, a: float, b: float) -> dict:
    """The main measures over [a, b) s, named `<measure>@<a>-<b>min`."""
    k0, k1 = int(round(a / rec.dt)), min(int(round(b / rec.dt)), len(rec.x))
    if k1 - k0 < 2:
        return {}
    part = Trajectory(rec.dt, *(getattr(rec, f.name)[k0:k1] for f in
                                dataclasses.fields(Trajectory) if f.name != "dt"))
    inner = summarize(dataclasses.replace(scenario, measure_from=0.0, windows=(), controller={
        **scenario.controller, "guidance_start": 0.0}), part, measures)
    tag = window_tag(a, b)
    out = {k + tag: inner[k] for k in WINDOW_MEASURES if k in inner}
    for i, share in enumerate(inner.get("share_per_axis", ())):
        out[f"share_axis{i + 1}{tag}"] = share
    return out


def _reward_measures(scenario: Scenario, rec: Trajectory) -> dict:
    """The reward r the teacher gave at each step (the same function, from the recorded
    velocities) and the factor rho the controller's C and h updates were scaled by, mean
    over the guided steps (what the control runs' learning rate follows)."""
    reward = make_teacher(scenario.teacher, scenario.teacher_params).reward  # (its own)
    k0 = int(round(float(scenario.controller.get("guidance_start", 0.0)) / rec.dt))
    r = reward.rewards(reward.measure_of_run(rec.linear_velocity[k0:],
                                             rec.angular_velocity[k0:],
                                             rec.angular_velocity_body[k0:]))
    gamma = float(scenario.controller.get("gamma", 0.0))
    return {"mean_reward": float(np.mean(r)) if len(r) else math.nan,
            "reward_factor": float(np.mean(reward.factor(r, gamma))) if len(r) else math.nan}


def summarize(scenario: Scenario, rec: Trajectory, measures: tuple[str, ...] = ()) -> dict:
    """All measures over the measured part of the run (t >= measure_from)."""
    k0 = int(round(scenario.measure_from / rec.dt))
    sl = slice(k0, None)
    out = {"measure_from_s": scenario.measure_from, "samples": int(len(rec.x) - k0)}
    out.update(metrics.mean_speeds(rec.linear_velocity[sl].astype(np.float64),
                                   rec.angular_velocity[sl].astype(np.float64)))
    out["spin_share"] = metrics.spin_share(rec.angular_velocity[sl].astype(np.float64), rec.dt)
    out["mean_abs_y"] = float(np.mean(np.abs(rec.y[sl])))
    # activity in time: a posture held (a frozen controller's feedback) has a mean |y| but
    # no motor_std; what the body does when homeokinesis explores it has both
    out["motor_std"] = float(np.mean(np.std(rec.y[sl], axis=0))) if len(rec.y) > k0 else 0.0
    out["teaching_error"] = metrics.teaching_error(rec.target[sl].astype(np.float64),
                                                   rec.y[sl].astype(np.float64))
    if "rolling_axis" in measures:  # the robot says which measures fit it
        axes = metrics.major_axis(rec.angular_velocity_body.astype(np.float64), rec.dt)[sl]
        out.update(metrics.axis_shares(axes))
        out.update(metrics.behaviour_measures(axes, rec.dt))
    xy = rec.position[sl, :2].astype(np.float64)
    out["coverage_cells"] = metrics.box_count(xy)
    out["coverage_per_window"] = metrics.box_count_per_window(xy, rec.dt)
    if "coverage" in measures:
        out["coverage_sensitivity"] = metrics.coverage_sensitivity(xy, rec.dt)
    out["distance_m"] = float(np.sum(np.linalg.norm(np.diff(rec.position[sl, :2], axis=0),
                                                    axis=1))) if len(rec.x) > k0 + 1 else 0.0
    # where it got to (start to end of the measured part): distance_m also sums jitter
    out["displacement_m"] = float(np.linalg.norm(rec.position[-1, :2] - rec.position[k0, :2])) \
        if len(rec.x) > k0 else 0.0
    out["forward_speed"] = float(np.mean(rec.linear_velocity[sl, 0])) if len(rec.x) > k0 \
        else 0.0  # m/s along the world's x (where a body's front points at its start)
    if scenario.teacher == "cross_motor_teacher":  # how far the taught pairing holds
        out["pair_correlation"] = metrics.pair_correlation(
            rec.y[sl].astype(np.float64), scenario.teacher_params.get("permutation", [1, 0]),
            scenario.teacher_params.get("signs", [1.0, 1.0]))
    if scenario.teacher == "reward_teacher":
        out.update(_reward_measures(scenario, rec))
    for a, b in zip(scenario.windows, scenario.windows[1:], strict=False):
        out.update(_window(scenario, rec, measures, a, b))
    if len(scenario.windows) > 2:  # and from the first boundary on, as one
        out.update(_window(scenario, rec, measures, scenario.windows[1], scenario.windows[-1]))
    for key, value in list(out.items()):
        if isinstance(value, float) and not math.isfinite(value):
            out[key] = None
    return out
