"""The physics of both engines side by side: the open-loop table of docs/physics.md.

    source ros_ws/activate && python scripts/physics_table.py [--closed-loop-seeds 4]

TwoWheeled: wheel commands held from rest, no noise: speed |v| and turning rate w_z after
10 s, the floor's load on body / left wheel / right wheel (share of the weight, mean of
the last 9 s), control steps without any floor contact. SPHERICAL: masses 1 and 2 driven
round (y = sin, cos) at a frequency, mean speed over the second of 60 s; the rest state's
sinking; the closed-loop free run (gamma 0, 10 min per seed, the first minute left out):
speed mean and quartiles. Prints a markdown table per robot.
"""
from __future__ import annotations

import argparse
import math

import numpy as np

from gso_sim_bridge.registry import make_robot

ENGINES = ("ode", "mujoco")
COMMANDS = ((1.0, 1.0), (1.0, -1.0), (0.5, 0.5), (1.0, 0.0), (1.0, 0.5), (0.0, 0.0))


def twowheeled(physics: str, y) -> dict:
    bot = make_robot("twowheeled", physics=physics, sensor_noise=0.0)
    loads, airborne = [], 0
    for _ in range(1000):
        bot.step(np.array(y))
        f = bot.floor_loads()
        loads.append([f.get("body", 0.0), f.get("wheel_left", 0.0), f.get("wheel_right", 0.0)])
        airborne += sum(loads[-1]) == 0
    gt = bot.ground_truth()
    share = np.mean(loads[100:], axis=0) / bot.weight
    return {"v": math.hypot(*gt.linear_velocity[:2]), "w": gt.angular_velocity[2],
            "share": share, "airborne": airborne, "sink": 0.25 - gt.position[2]}


def rolling(physics: str, frequency: float) -> float:
    ball = make_robot("spherical", physics=physics, sensor_noise=0.0)
    v = []
    for k in range(6000):
        t = 0.01 * k
        ball.step(np.array([math.sin(2 * math.pi * frequency * t),
                            math.cos(2 * math.pi * frequency * t), 0.0]))
        v.append(math.hypot(*ball.body_views.qvel[:2]))
    return float(np.mean(v[3000:]))


def sinking(physics: str) -> float:
    ball = make_robot("spherical", physics=physics, sensor_noise=0.0)
    for _ in range(300):
        ball.step(np.zeros(3))
    return 0.5 - ball.body_views.xpos[2]


def free_run(physics: str, seeds: int) -> np.ndarray:
    from gso_experiments.runner import run
    from gso_experiments.scenario import load_scenario
    speeds = []
    for seed in range(seeds):
        sc = load_scenario("spherical_free").with_overrides(minutes=10, seed=seed,
                                                            physics=physics)
        tr = run(sc).trajectory
        speeds.append(np.linalg.norm(tr.linear_velocity[6000:, :2], axis=1))
    return np.concatenate(speeds)


def rel(a: float, b: float) -> str:
    return f"{100 * (b - a) / abs(a):+.0f} %" if abs(a) > 1e-9 else "-"


if __name__ == "__main__":
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--closed-loop-seeds", type=int, default=4)
    a = p.parse_args()
    print("TwoWheeled, open loop from rest (10 s)\n")
    print("| command | ODE: v m/s, w_z rad/s | MuJoCo: v, w_z | MuJoCo - ODE | "
          "load body/left/right %, ODE | MuJoCo | steps off the floor, ODE / MuJoCo |")
    print("|---|---|---|---|---|---|---|")
    for y in COMMANDS:
        r = {e: twowheeled(e, y) for e in ENGINES}
        o, m = r["ode"], r["mujoco"]
        key = "w" if y[0] == -y[1] else "v"
        print(f"| ({y[0]:g}, {y[1]:g}) | {o['v']:.2f}, {o['w']:+.2f} | {m['v']:.2f}, "
              f"{m['w']:+.2f} | {key} {rel(o[key], m[key])} | "
              f"{'/'.join(f'{100 * s:.0f}' for s in o['share'])} | "
              f"{'/'.join(f'{100 * s:.0f}' for s in m['share'])} | {o['airborne']} / "
              f"{m['airborne']} |")
    rest = {e: twowheeled(e, (0.0, 0.0))["sink"] for e in ENGINES}
    print(f"\nrest: sinking ODE {1000 * rest['ode']:.1f} mm, MuJoCo {1000 * rest['mujoco']:.1f} mm")
    print("\nSPHERICAL\n")
    print("| | ODE | MuJoCo | MuJoCo - ODE |")
    print("|---|---|---|---|")
    for f in (0.5, 1.0, 2.0):
        o, m = rolling("ode", f), rolling("mujoco", f)
        print(f"| rolling drive {f:g} Hz, m/s | {o:.2f} | {m:.2f} | {rel(o, m)} |")
    o, m = sinking("ode"), sinking("mujoco")
    print(f"| sinking at rest, cm | {100 * o:.2f} | {100 * m:.2f} | {rel(o, m)} |")
    if a.closed_loop_seeds > 0:
        v = {e: free_run(e, a.closed_loop_seeds) for e in ENGINES}
        for label, fn in (("mean", np.mean), ("p25", lambda x: np.percentile(x, 25)),
                          ("median", np.median), ("p75", lambda x: np.percentile(x, 75)),
                          ("p90", lambda x: np.percentile(x, 90))):
            o, m = float(fn(v["ode"])), float(fn(v["mujoco"]))
            print(f"| free run (gamma 0, {a.closed_loop_seeds} x 10 min) speed {label}, m/s | "
                  f"{o:.2f} | {m:.2f} | {rel(o, m)} |")
