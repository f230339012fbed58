"""Figures of a sweep in the style of the paper's (matplotlib PNG, headless)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from .scenario import Scenario  # noqa: E402
from .sweep import gamma_key, run_id  # noqa: E402


def coloured_noise_level(sigma: float = 0.05, tau: float = 0.1, m: int = 2) -> float:
    """E||n||^2 of LpzRobots' coloured uniform noise over m channels (stationary):
    Var n = tau sigma^2 Var(U) / (1 - (1 - tau)^2), Var(U(-1, 1)) = 1/3."""
    return m * tau * sigma**2 / 3.0 / (1.0 - (1.0 - tau) ** 2)


def _gamma_axis(ax, gammas):
    """Log gamma axis; gamma = 0 drawn one decade left of the smallest gamma."""
    pos = [g for g in gammas if g > 0]
    zero_at = (min(pos) / 10.0) if pos else 1e-3
    xs = [g if g > 0 else zero_at for g in gammas]
    ax.set_xscale("log")
    ticks = sorted(set(xs))
    ax.set_xticks(ticks)
    ax.set_xticklabels(["0" if t == zero_at else f"{t:g}" for t in ticks])
    ax.set_xlabel("guidance factor γ")
    return np.array(xs)


def _series(per_gamma, key):
    gammas = sorted(float(g) for g in per_gamma)
    mean = [per_gamma[gamma_key(g)].get(key, {}).get("mean", np.nan) for g in gammas]
    std = [per_gamma[gamma_key(g)].get(key, {}).get("std", np.nan) for g in gammas]
    return gammas, np.array(mean, dtype=float), np.array(std, dtype=float)


def plot_sweep(out: Path, scenario: Scenario) -> Path:
    doc = json.loads((out / "sweep.json").read_text())
    per = doc["per_gamma"]
    path = out / "figure.png"
    if not per:
        return path
    if scenario.teacher == "sensor_teacher":
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for i, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
            g, mean, std = _series(per, f"share_axis{i + 1}")
            xs = _gamma_axis(axes[0], g)
            axes[0].errorbar(xs, 100 * mean, 100 * std, marker="o", capsize=3, color=colour,
                             label=f"axis {i + 1}")
        axes[0].axhline(100 / 3, color="grey", ls=":", lw=1)
        axes[0].set_ylabel("rotation about axis, % of rotating time")
        axes[0].legend()
        g, mean, std = _series(per, "axis_changes")
        axes[1].errorbar(_gamma_axis(axes[1], g), mean, std, marker="o", capsize=3, color="k")
        axes[1].set_ylabel("number of changes of the major axis")
        fig.suptitle(f"SPHERICAL, distal teaching x_G = (0, x2, x3) "
                     f"({per[next(iter(per))]['runs']} runs per γ, mean ± std)")
    elif scenario.teacher == "motor_teacher":
        fig, ax = plt.subplots(figsize=(5.5, 4))
        g, mean, std = _series(per, "teaching_error")
        keep = [i for i, v in enumerate(g) if v > 0]
        xs = _gamma_axis(ax, [g[i] for i in keep])
        ax.errorbar(xs, mean[keep], std[keep], marker="o", capsize=3, color="k")
        ax.axhline(coloured_noise_level(scenario.bridge.get("sensor_noise", 0.05)),
                   color="grey", ls=":", label="sensor noise level")
        ax.set_yscale("log")
        ax.set_ylabel("E_G = <||y_G - y||²>")
        ax.legend()
        fig.suptitle("TwoWheeled, motor teaching")
    elif scenario.teacher == "cross_motor_teacher":
        fig, axes = plt.subplots(1, 4, figsize=(17, 4))
        g, mean, std = _series(per, "coverage_relative")
        axes[0].errorbar(_gamma_axis(axes[0], g), mean, std, marker="o", capsize=3,
                         color="grey", label="whole run (saturates)")
        g, mean, std = _series(per, "coverage_per_window_relative")
        axes[0].errorbar(_gamma_axis(axes[0], g), mean, std, marker="o", capsize=3,
                         color="k", label="per 60 s window")
        axes[0].set_ylabel("area coverage (relative to γ = 0)")
        axes[0].legend(fontsize=8)
        for ax, key, label in zip(axes[1:3], ("mean_abs_v", "mean_abs_omega_z"),
                                  ("<|v|> (m/s)", "<|ω_z|> (rad/s)"), strict=True):
            g, mean, std = _series(per, key)
            ax.errorbar(_gamma_axis(ax, g), mean, std, marker="o", capsize=3, color="k")
            ax.set_ylabel(label)
        for g in sorted(float(k) for k in per):
            f = out / "runs" / f"{run_id(g, 0)}.npz"
            if f.exists():
                with np.load(f) as d:
                    axes[3].plot(d["position"][:, 0], d["position"][:, 1], lw=0.6,
                                 label=f"γ = {g:g}")
        half = scenario.bridge.get("arena_size", 5.0)
        axes[3].set_xlim(-half, half)
        axes[3].set_ylim(-half, half)
        axes[3].set_aspect("equal")
        axes[3].legend(fontsize=7)
        axes[3].set_title("example trajectories (seed 0)")
        fig.suptitle("TwoWheeled in a cluttered arena, cross-motor teaching")
    else:
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        for ax, key in zip(axes, ("mean_abs_v", "mean_abs_omega_z"), strict=True):
            g, mean, std = _series(per, key)
            ax.errorbar(_gamma_axis(ax, g), mean, std, marker="o", capsize=3, color="k")
            ax.set_ylabel(key)
        fig.suptitle(scenario.name)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path
