"""Figures of a sweep in the style of the paper's (matplotlib PNG, headless)."""

from __future__ import annotations

import json
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from gso_msgs_py.files import atomic_file  # noqa: E402

from .scenario import FIGURE_ITEMS, Scenario  # noqa: E402
from .sweep import run_id  # noqa: E402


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
    ax.set_xticks([], minor=True)
    # rotated: neighbouring values such as 0.001 and 0.003 do not overlap
    ax.set_xticklabels(["0" if t == zero_at else f"{t:g}" for t in ticks], rotation=45,
                       ha="right", fontsize=8)
    ax.set_xlabel("guidance factor γ")
    return np.array(xs)


def _bars(ax, xs, mean, std, **kw):
    """mean ± std, the lower bar clipped at 0 (for counts and other quantities >= 0)."""
    lower = np.minimum(std, np.where(np.isfinite(mean), np.maximum(mean, 0.0), 0.0))
    return ax.errorbar(xs, mean, [lower, std], marker="o", capsize=3, **kw)


def protocol(doc: dict) -> str:
    """'N runs x M min per γ (seeds 0..N-1)' of a sweep."""
    minutes = (doc.get("duration_s") or 0) / 60.0
    seeds = doc.get("seeds") or next(iter(doc["per_gamma"].values()))["runs"]
    return f"{seeds} runs × {minutes:g} min per γ, seeds 0-{seeds - 1}; mean ± std"


def _series(per_gamma, key):
    keys = sorted(per_gamma, key=float)  # (keys of older sweeps: "0", "1" - any float text)
    gammas = [float(k) for k in keys]
    mean = [per_gamma[k].get(key, {}).get("mean", np.nan) for k in keys]
    std = [per_gamma[k].get(key, {}).get("std", np.nan) for k in keys]
    return gammas, np.array(mean, dtype=float), np.array(std, dtype=float)


def _trajectory_panels(fig, grid, out: Path, scenario: Scenario, gammas) -> None:
    """One small panel per γ (bottom row): the seed-0 trajectory with walls and obstacles."""
    from gso_sim_bridge.robots import BRIDGE_DEFAULTS, ArenaConfig
    b = {**BRIDGE_DEFAULTS, **scenario.bridge}
    arena = ArenaConfig(kind=b["arena"], half_size=b["arena_size"], obstacles=b["obstacles"],
                        layout_seed=b["arena_seed"])
    boxes = arena.obstacle_layout() if arena.kind == "cluttered" else []
    half = arena.half_size
    for i, g in enumerate(gammas):
        ax = fig.add_subplot(grid[0, i])
        for x, y, sx, sy, yaw in boxes:
            corners = np.array([[-sx, -sy], [sx, -sy], [sx, sy], [-sx, sy], [-sx, -sy]])
            rot = np.array([[np.cos(yaw), -np.sin(yaw)], [np.sin(yaw), np.cos(yaw)]])
            c = corners @ rot.T + (x, y)
            ax.fill(c[:, 0], c[:, 1], color="0.6")
        f = out / "runs" / f"{run_id(g, 0)}.npz"
        if f.exists():
            with np.load(f) as d:
                ax.plot(d["position"][:, 0], d["position"][:, 1], lw=0.4, color="tab:blue")
        ax.plot([-half, half, half, -half, -half], [-half, -half, half, half, -half], "k-",
                lw=1)
        ax.set_xlim(-half - 0.2, half + 0.2)
        ax.set_ylim(-half - 0.2, half + 0.2)
        ax.set_aspect("equal")
        ax.set_xticks([])
        ax.set_yticks([])
        ax.set_title(f"γ = {g:g}", fontsize=9)


def _panel_axis_shares(ax, per, scenario):
    for i, colour in enumerate(("tab:red", "tab:green", "tab:blue")):
        g, mean, std = _series(per, f"share_axis{i + 1}")
        _bars(ax, _gamma_axis(ax, g), 100 * mean, 100 * std, color=colour,
              label=f"axis {i + 1}")
    ax.axhline(100 / 3, color="grey", ls=":", lw=1)
    ax.set_ylabel("rotation about axis, % of rotating time")
    ax.legend()


def _panel_behaviour_changes(ax, per, scenario):
    key = "behaviour_changes" if any("behaviour_changes" in v for v in per.values()) \
        else "axis_changes"
    g, mean, std = _series(per, key)
    _bars(ax, _gamma_axis(ax, g), mean, std, color="k")
    ax.set_ylabel("behaviour changes (dwell 2 s)" if key == "behaviour_changes"
                  else "changes of the major axis (raw)")


def _panel_teaching_error(ax, per, scenario):
    g, mean, std = _series(per, "teaching_error")
    keep = [i for i, v in enumerate(g) if v > 0]  # (no teaching without gamma)
    _bars(ax, _gamma_axis(ax, [g[i] for i in keep]), mean[keep], std[keep], color="k")
    from gso_sim_bridge.robots import BRIDGE_DEFAULTS
    b = {**BRIDGE_DEFAULTS, **scenario.bridge}
    ax.axhline(coloured_noise_level(b["sensor_noise"], b["noise_tau"]),
               color="grey", ls=":", label="sensor noise level")
    ax.set_yscale("log")
    ax.set_ylabel("E_G = <||y_G - y||²>")
    ax.legend()


def _panel_coverage(ax, per, scenario):
    g, mean, std = _series(per, "coverage_relative")
    _bars(ax, _gamma_axis(ax, g), mean, std, color="grey", label="whole run (saturates)")
    g, mean, std = _series(per, "coverage_per_window_relative")
    _bars(ax, _gamma_axis(ax, g), mean, std, color="k", label="per 60 s window")
    ax.set_ylabel("area coverage (relative to γ = 0)")
    ax.legend(fontsize=8)


def _simple(key: str, label: str):
    def panel(ax, per, scenario):
        g, mean, std = _series(per, key)
        _bars(ax, _gamma_axis(ax, g), mean, std, color="k")
        ax.set_ylabel(label)
    return panel


# The panels a scenario may ask for (its params file: scenario: figure: [...]), one per
# measure of metrics.py; `trajectories` adds a row of seed-0 paths, one per gamma.
PANELS = {
    "axis_shares": _panel_axis_shares,
    "behaviour_changes": _panel_behaviour_changes,
    "teaching_error": _panel_teaching_error,
    "coverage": _panel_coverage,
    "mean_abs_v": _simple("mean_abs_v", "<|v|> (m/s)"),
    "mean_abs_omega_z": _simple("mean_abs_omega_z", "<|ω_z|> (rad/s)"),
    "spin_share": _simple("spin_share", "share of time spinning (|ω_z| ≥ 1 rad/s)"),
    "distance_m": _simple("distance_m", "distance travelled (m)"),
    "mean_abs_y": _simple("mean_abs_y", "activity <|y|>"),
    "displacement_m": _simple("displacement_m", "displacement, start to end (m)"),
    "pair_correlation": _simple("pair_correlation", "correlation of the taught pairs"),
}
TRAJECTORIES = "trajectories"
if set(PANELS) | {TRAJECTORIES} != set(FIGURE_ITEMS):  # (the names params files use)
    raise ImportError("figures.PANELS and scenario.FIGURE_ITEMS name different panels")


def plot_sweep(out: Path, scenario: Scenario) -> Path:
    """The sweep's figure: one panel per measure the scenario names (scenario.figure),
    optionally the trajectories below; title: the scenario's title and the protocol."""
    doc = json.loads((out / "sweep.json").read_text())
    per = doc["per_gamma"]
    path = out / "figure.png"
    if not per:
        return path
    names = [n for n in scenario.figure if n != TRAJECTORIES]
    paths = TRAJECTORIES in scenario.figure
    gammas = sorted(float(k) for k in per)
    width = max(4.5 * len(names), 2.0 * len(gammas) if paths else 0.0, 5.5)
    fig = plt.figure(figsize=(width, 8 if paths else 4))
    rows = fig.add_gridspec(2 if paths else 1, 1, height_ratios=(1.3, 1) if paths else None)
    cells = rows[0].subgridspec(1, len(names))
    for i, name in enumerate(names):
        PANELS[name](fig.add_subplot(cells[0, i]), per, scenario)
    if paths:
        _trajectory_panels(fig, rows[1].subgridspec(1, len(gammas)), out, scenario, gammas)
    title = scenario.title or scenario.name
    fig.suptitle(f"{title}; {protocol(doc)}" + ("; below: seed 0 of each γ" if paths else ""),
                 fontsize=10)
    fig.tight_layout()
    save_figure(fig, path)
    return path


def save_figure(fig, path: Path) -> None:
    """PNG, written whole or not at all (see atomic_file); the figure is closed."""
    try:
        with atomic_file(path, "wb") as f:
            fig.savefig(f, format="png", dpi=110)
    finally:
        plt.close(fig)
