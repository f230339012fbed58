#!/usr/bin/env python3
"""How fast can our SPHERICAL roll at all? Open-loop drives of the three masses,
y = (0, A sin(2 pi f t), A cos(2 pi f t)) (a rotating pendulum about body axis 1, the
drive that rolls a three-mass ball), for a grid of f and A; each run 60 s from rest,
mean |v| over the last 30 s. The controller-free maximum is the mechanical ceiling
the speed reward has to work against.

Run: source ros_ws/activate && python scripts/spherical_top_speed.py
"""
from __future__ import annotations

import numpy as np

from gso_sim_bridge.registry import make_robot


def mean_speed(freq: float, amp: float, seconds: float = 60.0) -> float:
    robot = make_robot("spherical", sensor_noise=0.0)
    robot.reset()
    dt = robot.control_period
    steps = int(seconds / dt)
    speeds = []
    for k in range(steps):
        ph = 2 * np.pi * freq * k * dt
        robot.step(np.array([0.0, amp * np.sin(ph), amp * np.cos(ph)]))
        if k >= steps // 2:
            speeds.append(np.linalg.norm(robot.ground_truth().linear_velocity[:2]))
    return float(np.mean(speeds))


if __name__ == "__main__":
    print("open-loop rotating drive: mean |v| (m/s) over the last 30 of 60 s")
    freqs = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0)
    print("amplitude \\\\ f (Hz) " + " ".join(f"{f:6.1f}" for f in freqs))
    best = (0.0, None)
    for amp in (0.5, 1.0):
        row = [mean_speed(f, amp) for f in freqs]
        best = max(best, max(zip(row, [(f, amp) for f in freqs], strict=True)))
        print(f"  {amp:4.1f}             " + " ".join(f"{v:6.2f}" for v in row))
    print(f"fastest: {best[0]:.2f} m/s at f = {best[1][0]} Hz, amplitude {best[1][1]}")
