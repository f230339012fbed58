"""The reward sweeps against their controls, from docs/results/<engine>/: per reward and
engine, a markdown table (per gamma: the rewarded runs, their control - unrewarded, eps_C
times the rewarded runs' mean reward factor - in minutes 0-5 and 5-30, and the factor),
and the time course in 5-minute windows as a figure (<engine>/reward_<kind>_windows.png).

    source ros_ws/activate && python scripts/reward_table.py speed mean_abs_v
    python scripts/reward_table.py spin mean_abs_omega_z
    python scripts/reward_table.py axis share_axis1
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / "docs" / "results"
WINDOWS = ["0-5", "5-10", "10-15", "15-20", "20-25", "25-30"]


def cell(per: dict, gamma: float, key: str) -> dict | None:
    for g, v in per.items():
        if float(g) == gamma:
            return v.get(key)
    return None


def fmt(c: dict | None) -> str:
    return "-" if c is None else f"{c['mean']:.3g} ± {c['std']:.2g}"


def main() -> int:
    kind, key = sys.argv[1], sys.argv[2]
    for engine in ("ode", "mujoco"):
        name = f"reward_{kind}"
        path = DATA / engine / f"{name}_sweep.json"
        if not path.is_file():
            print(f"({engine}: no {path.name})")
            continue
        per = json.loads(path.read_text())["per_gamma"]
        gammas = sorted(float(g) for g in per)
        controls = {g: json.loads(p.read_text())["per_gamma"]["0.0"] for g in gammas
                    if g > 0 and (p := DATA / engine / f"{name}_control_g{g:g}_sweep.json")
                    .is_file()}
        print(f"\n{engine}, {key}:\n")
        print("| γ | min 0-5 rewarded | min 0-5 control | min 5-30 rewarded | min 5-30 control "
              "| reward factor |")
        print("|---|---|---|---|---|---|")
        for g in gammas:
            ctl = controls.get(g, {})
            print(f"| {g:g} | {fmt(cell(per, g, key + '@0-5min'))} | "
                  f"{fmt(ctl.get(key + '@0-5min')) if g > 0 else '(unrewarded)'} | "
                  f"{fmt(cell(per, g, key + '@5-30min'))} | "
                  f"{fmt(ctl.get(key + '@5-30min')) if g > 0 else '(unrewarded)'} | "
                  f"{fmt(cell(per, g, 'reward_factor'))} |")
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        xs = [2.5 + 5 * i for i in range(len(WINDOWS))]
        for g, style in ((0.0, "k-o"), (0.99, "r-o")):
            ys = [cell(per, g, f"{key}@{w}min") for w in WINDOWS]
            if all(ys):
                ax.errorbar(xs, [y["mean"] for y in ys], [y["std"] for y in ys], fmt=style,
                            capsize=3, label="unrewarded" if g == 0 else f"rewarded, γ = {g:g}")
        if 0.99 in controls:
            ys = [controls[0.99].get(f"{key}@{w}min") for w in WINDOWS]
            if all(ys):
                ax.errorbar(xs, [y["mean"] for y in ys], [y["std"] for y in ys], fmt="b--s",
                            capsize=3, label="control of γ = 0.99")
        ax.set_xlabel("simulated minutes (5-min windows)")
        ax.set_ylabel(key)
        ax.set_title(f"{name} ({engine}): 10 seeds, mean ± std", fontsize=10)
        ax.legend(fontsize=8)
        fig.tight_layout()
        fig.savefig(DATA / engine / f"{name}_windows.png", dpi=110)
        plt.close(fig)
    return 0


if __name__ == "__main__":
    sys.exit(main())
