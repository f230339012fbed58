"""The guest bodies (robot mjcf): Gymnasium's six MuJoCo bodies and a body of our own
(tests/data/mjcf/quadruped8.xml), each run by homeokinesis without guidance, beside the
same controller frozen (eps_C = eps_A = 0: its initial feedback only, nothing learned) as
the control. Prints the markdown table of docs/results.md ("Any robot") and writes a
picture of each body at the end of its seed-0 run to docs/results/guests/<body>.png.

    source ros_ws/activate && python scripts/guests.py [--minutes 2] [--seeds 3]
"""
from __future__ import annotations

import argparse
import dataclasses
from pathlib import Path

import numpy as np

from gso_experiments.runner import run
from gso_experiments.scenario import load_scenario
from gso_sim_bridge import render
from gso_sim_bridge.registry import make_robot

ROOT = Path(__file__).resolve().parents[1]
BODIES = ["ant", "half_cheetah", "hopper", "walker2d", "swimmer", "humanoid"]
OWN = ROOT / "tests" / "data" / "mjcf" / "quadruped8.xml"
MEASURES = ("mean_abs_y", "motor_std", "distance_m", "displacement_m")


def scenario(body: str, tmp: Path):
    if body != "quadruped8":
        return load_scenario(f"{body}_free")
    mine = tmp / "quadruped8.yaml"  # nothing but the two parameters
    mine.write_text(f"/**/sim_bridge:\n  ros__parameters:\n    robot: mjcf\n"
                    f"    model: {OWN}\n")
    return load_scenario(str(mine))


def main() -> None:
    a = argparse.ArgumentParser()
    a.add_argument("--minutes", type=float, default=2.0)
    a.add_argument("--seeds", type=int, default=3)
    args = a.parse_args()
    pictures = ROOT / "docs" / "results" / "guests"
    pictures.mkdir(parents=True, exist_ok=True)
    print("| body | n × m | " + " | ".join(f"{m} (frozen)" for m in MEASURES)
          + " | finite |")
    print("|---" * (len(MEASURES) + 3) + "|")
    for body in [*BODIES, "quadruped8"]:
        sc = scenario(body, pictures).with_overrides(minutes=args.minutes)
        frozen_sc = dataclasses.replace(sc, controller={**sc.controller, "eps_c": 0.0,
                                                        "eps_a": 0.0})
        rows = {"learned": [], "frozen": []}
        finite = True
        for seed in range(args.seeds):
            for kind, s in (("learned", sc), ("frozen", frozen_sc)):
                res = run(s.with_overrides(seed=seed))
                rows[kind].append([res.summary[m] for m in MEASURES])
                finite &= bool(res.summary["controller_state_finite"])
                if seed == 0 and kind == "learned":
                    robot = make_robot("mjcf", model=sc.bridge["model"], seed=0)
                    for y in res.trajectory.y:  # (the same motors: the same physics)
                        robot.step(np.asarray(y, dtype=np.float64))
                    render.save_png(robot, pictures / f"{body}.png")
                    size = f"{robot.n} × {robot.m}"
        learned, frozen = np.array(rows["learned"]), np.array(rows["frozen"])
        cells = [f"{learned[:, i].mean():.3f} ± {learned[:, i].std():.3f} "
                 f"({frozen[:, i].mean():.3f})" for i in range(len(MEASURES))]
        print(f"| {body} | {size} | " + " | ".join(cells) + f" | {'yes' if finite else 'NO'} |")
    (pictures / "quadruped8.yaml").unlink(missing_ok=True)


if __name__ == "__main__":
    main()
