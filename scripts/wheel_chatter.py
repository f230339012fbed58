"""Why the MuJoCo TwoWheeled stands under strong cross-motor teaching (docs/results.md, Fig. 6):
its wheels chatter. Runs twowheeled_cross_motor on MuJoCo at the model's 1 ms physics step and
at 0.5 ms, and on ODE, for a few gamma and seeds, and counts, physics step by physics step,
the control steps in which a wheel's joint speed changed sign between two consecutive physics
steps while above 0.5 rad/s on both (a 500 Hz reversal: the wheel is not turning, it
buzzes). Prints per engine/step and gamma: <|v|>, <|y|>, the chatter share and the mean
absolute sensor-minus-motor offset (what the controller's bias h learns to cancel).

    source ros_ws/activate && python scripts/wheel_chatter.py [--minutes 5] [--seeds 3]

The physics step by step is the same physics as the robot's own step (the motor command is
set before every physics step either way); only the counting is added.
"""
from __future__ import annotations

import argparse

import numpy as np

from gso_experiments.runner import Episode
from gso_experiments.scenario import load_scenario

FAST = 0.5  # rad/s: a wheel above this on both sides of a sign change chatters


def counting(robot):
    """Replace the MuJoCo robot's per-control-step physics by the same physics steps one at
    a time; returns a list that gets one bool per control step (a wheel chattered)."""
    n, advance, seen = robot.substeps, robot._advance, []
    dofs = robot._wheel_dofs

    def step(motors):
        robot.substeps = 1
        prev, flip = robot.data.qvel[dofs].copy(), False
        for _ in range(n):
            advance(motors)
            now = robot.data.qvel[dofs]
            flip |= bool(np.any((prev * now < 0) & (np.abs(prev) > FAST) & (np.abs(now) > FAST)))
            prev = now.copy()
        robot.substeps = n
        seen.append(flip)
    robot._advance = step
    return seen


def one(physics: str, substeps: int, gamma: float, seed: int, minutes: float) -> dict:
    sc = load_scenario("twowheeled_cross_motor").with_overrides(
        minutes=minutes, gamma=gamma, seed=seed, physics=physics)
    if substeps:
        sc.bridge["physics_substeps"] = substeps
    ep = Episode(sc)
    seen = counting(ep.robot) if physics == "mujoco" else []
    v, y, off = [], [], []
    for _ in range(int(minutes * 60 * 10)):  # 10 control steps at a time
        ep.advance(10)
        v.append(float(np.hypot(*ep.robot.ground_truth().linear_velocity[:2])))
        y.append(float(np.abs(ep.y_prev).mean()))
        off.append(float(np.abs(ep.robot.clean_sensors() - ep.y_prev).mean()))
    return {"v": np.mean(v), "y": np.mean(y), "chatter": np.mean(seen) if seen else 0.0,
            "offset": np.mean(off)}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--minutes", type=float, default=5.0)
    ap.add_argument("--seeds", type=int, default=3)
    ap.add_argument("--gammas", type=float, nargs="+", default=[0.0, 0.03, 0.1, 0.3])
    a = ap.parse_args()
    print("| engine, physics step | γ | ⟨abs(v)⟩ m/s | ⟨abs(y)⟩ | control steps with a "
          "chattering wheel | ⟨abs(x - y)⟩ |")
    print("|---|---|---|---|---|---|")
    for physics, substeps, label in (("ode", 0, "ODE, 10 ms"), ("mujoco", 0, "MuJoCo, 1 ms"),
                                     ("mujoco", 20, "MuJoCo, 0.5 ms")):
        for g in a.gammas:
            rows = [one(physics, substeps, g, s, a.minutes) for s in range(a.seeds)]
            col = {k: (np.mean([r[k] for r in rows]), np.std([r[k] for r in rows]))
                   for k in rows[0]}
            print(f"| {label} | {g:g} | {col['v'][0]:.3f} ± {col['v'][1]:.3f} | "
                  f"{col['y'][0]:.3f} ± {col['y'][1]:.3f} | "
                  f"{100 * col['chatter'][0]:.1f} % ± {100 * col['chatter'][1]:.1f} | "
                  f"{col['offset'][0]:.3f} |", flush=True)


if __name__ == "__main__":
    main()
