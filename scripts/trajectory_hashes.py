"""A fingerprint of every paper scenario's trajectory on each engine: the sha256 of a short
in-process run's record (sensors, motors, motor targets, body positions; float64), seed 0,
guided from the first step. Run it before and after a change that must not change any
trajectory (a refactor): the lines must be the same. Machine-bound (floating point):
compare runs on one machine.

    source ros_ws/activate && python scripts/trajectory_hashes.py [--minutes 0.2]
"""
from __future__ import annotations

import argparse
import hashlib

import numpy as np

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario
from gso_sim_bridge import ode_lib

SCENARIOS = ("spherical_free", "spherical_distal", "spherical_reward_speed",
             "spherical_reward_spin", "twowheeled_motor_teaching", "twowheeled_cross_motor")


def fingerprint(name: str, physics: str, minutes: float) -> str:
    sc = load_scenario(name).with_overrides(minutes=minutes, physics=physics, seed=0)
    sc.controller["guidance_start"] = 0.0
    rec = run(sc, dtype=np.float64).trajectory
    h = hashlib.sha256()
    for a in (rec.x, rec.y, rec.target, rec.position):
        h.update(np.ascontiguousarray(a, dtype=np.float64).tobytes())
    return h.hexdigest()[:16]


def main() -> None:
    a = argparse.ArgumentParser()
    a.add_argument("--minutes", type=float, default=0.2)
    minutes = a.parse_args().minutes
    engines = ("mujoco", "ode") if ode_lib.available() else ("mujoco",)
    for name in SCENARIOS:
        for physics in engines:
            print(f"{name:28s} {physics:6s} {fingerprint(name, physics, minutes)}")


if __name__ == "__main__":
    main()
