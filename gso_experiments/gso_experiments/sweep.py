"""gamma sweeps that lose nothing.

Layout of a sweep folder (default `out/sweeps/<scenario>/`):
    runs/g<gamma>_s<seed>.json        one finished run: scenario, gamma, seed, summary
    runs/g<gamma>_s<seed>.error.json  a failed run: seed, error, traceback
    runs/g<gamma>_s<seed>.npz         example trajectories (seed 0 only, every 10th step)
    runs.csv                          tidy table: one row per run
    sweep.json                        per gamma: mean and std of every measure, + meta
Each run is written atomically the moment it ends; a rerun skips finished runs.
"""

from __future__ import annotations

import csv
import json
import multiprocessing as mp
import os
import tempfile
import time
import traceback
from pathlib import Path

import numpy as np

from .runner import run
from .scenario import Scenario

EXAMPLE_SEED = 0


def run_id(gamma: float, seed: int) -> str:
    return f"g{gamma:g}_s{seed}"


def write_json(path: Path, doc: dict) -> None:
    """Atomic: a crash mid-write never leaves a broken file."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, suffix=".tmp")
    with os.fdopen(fd, "w") as f:
        json.dump(doc, f, indent=1)
    os.replace(tmp, path)


def _one(job) -> tuple[str, bool, str]:
    scenario, gamma, seed, runs_dir = job
    rid = run_id(gamma, seed)
    try:
        sc = scenario.with_overrides(gamma=gamma, seed=seed)
        res = run(sc, record=(seed == EXAMPLE_SEED))
        if res.trajectory is not None:
            tr = res.trajectory
            np.savez_compressed(runs_dir / f"{rid}.npz", position=tr.position[::10],
                                y=tr.y[::10], dt=tr.dt * 10)
        write_json(runs_dir / f"{rid}.json", {
            "scenario": sc.name, "gamma": gamma, "seed": seed, "minutes": res.minutes,
            "wall_seconds": res.wall_seconds, "summary": res.summary,
            "counters": res.counters})
        (runs_dir / f"{rid}.error.json").unlink(missing_ok=True)
        return rid, True, ""
    except Exception as exc:  # reported, the others go on
        write_json(runs_dir / f"{rid}.error.json", {
            "gamma": gamma, "seed": seed, "error": repr(exc),
            "traceback": traceback.format_exc()})
        return rid, False, repr(exc)


def sweep(scenario: Scenario, gammas: list[float], seeds: int, out: Path,
          workers: int | None = None, show_progress: bool = True) -> dict:
    """Run every (gamma, seed) not yet done; then aggregate everything there is."""
    runs_dir = out / "runs"
    runs_dir.mkdir(parents=True, exist_ok=True)
    minutes = scenario.duration / 60.0
    for r in load_runs(out):
        if abs(r["minutes"] - minutes) > 1e-9 or r["scenario"] != scenario.name:
            raise ValueError(f"{out} holds runs of {r['scenario']} with {r['minutes']:g} min; "
                             f"this sweep is {scenario.name} with {minutes:g} min: use "
                             "another --out")
    todo = [(scenario, float(g), s, runs_dir) for g in gammas for s in range(seeds)
            if not (runs_dir / f"{run_id(float(g), s)}.json").exists()]
    workers = workers or os.cpu_count() or 1
    failures = []
    t0 = time.perf_counter()
    if todo:
        from tqdm import tqdm
        bar = tqdm(total=len(todo), desc=f"{scenario.name}", unit="run",
                   disable=not show_progress)
        ctx = mp.get_context("spawn" if os.environ.get("GSO_SPAWN") else "fork")
        with ctx.Pool(min(workers, len(todo))) as pool:
            for rid, ok, err in pool.imap_unordered(_one, todo):
                bar.update(1)
                if not ok:
                    failures.append((rid, err))
                    bar.write(f"run {rid} failed: {err}")
        bar.close()
    doc = aggregate(out, scenario)
    doc["wall_seconds_this_call"] = time.perf_counter() - t0
    doc["failed"] = [{"run": r, "error": e} for r, e in failures]
    write_json(out / "sweep.json", doc)
    return doc


def load_runs(out: Path) -> list[dict]:
    return [json.loads(p.read_text()) for p in sorted((out / "runs").glob("g*_s*.json"))
            if not p.name.endswith(".error.json")]


def flat(summary: dict) -> dict:
    """Summary with list values spread into columns (share_per_axis -> share_axis1..)."""
    row = {}
    for key, value in summary.items():
        if key == "share_per_axis":
            for i, v in enumerate(value):
                row[f"share_axis{i + 1}"] = v
        elif isinstance(value, (int, float, bool)) or value is None:
            row[key] = value
    return row


def aggregate(out: Path, scenario: Scenario | None = None) -> dict:
    runs = load_runs(out)
    rows = [{"gamma": r["gamma"], "seed": r["seed"], "minutes": r["minutes"],
             "wall_seconds": r["wall_seconds"], **flat(r["summary"])} for r in runs]
    if rows:
        keys = list(dict.fromkeys(k for row in rows for k in row))
        with open(out / "runs.csv", "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=keys)
            w.writeheader()
            w.writerows(rows)
    per_gamma = {}
    base = {key: [r[key] for r in rows if r["gamma"] == 0 and key in r]
            for key in ("coverage_cells", "coverage_per_window")}
    for g in sorted({r["gamma"] for r in rows}):
        group = [r for r in rows if r["gamma"] == g]
        stats = {"runs": len(group)}
        for key in group[0]:
            if key in ("gamma", "seed"):
                continue
            vals = [r[key] for r in group if isinstance(r.get(key), (int, float))
                    and not isinstance(r.get(key), bool)]
            if vals:
                stats[key] = {"mean": float(np.mean(vals)), "std": float(np.std(vals))}
        for key, name in (("coverage_cells", "coverage_relative"),
                          ("coverage_per_window", "coverage_per_window_relative")):
            if base[key] and all(key in r for r in group):
                rel = [r[key] / np.mean(base[key]) for r in group]
                stats[name] = {"mean": float(np.mean(rel)), "std": float(np.std(rel))}
        per_gamma[f"{g:g}"] = stats
    return {"scenario": scenario.name if scenario else None,
            "duration_s": scenario.duration if scenario else None,
            "total_runs": len(rows),
            "simulated_hours": float(sum(r["minutes"] for r in rows) / 60.0),
            "run_wall_seconds": float(sum(r["wall_seconds"] for r in rows)),
            "per_gamma": per_gamma}
