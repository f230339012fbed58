"""gamma sweeps that lose nothing.

Layout of a sweep folder (default `out/sweeps/<scenario>/`):
    runs/g<gamma>_s<seed>.json        one finished run: scenario, its fingerprint, gamma,
                                      seed, summary (<gamma>: repr of the float, so two
                                      different gammas never share a file)
    runs/g<gamma>_s<seed>.error.json  a failed run: seed, error, traceback
    runs/g<gamma>_s<seed>.npz         example trajectories (seed 0 only, every 10th step)
    runs.csv                          tidy table: one row per run (results only: the wall
                                      time of each run is in its json and in sweep.json)
    sweep.json                        per gamma: mean and std of every measure, + meta
Each run is written atomically, by the driver, the moment it ends; a rerun skips
finished runs. The runs are computed by a local process pool or by Ray tasks
(`backend`); the files are the same either way.
Only runs of this sweep count (for skipping and for the tables): same scenario
fingerprint (every parameter but gamma and seed), a gamma of the sweep, a seed
of the sweep, and a file name that matches its content. Anything else in the
folder (other sweeps' runs, forged or broken files) is left alone and reported.
"""

from __future__ import annotations

import csv
import dataclasses
import json
import multiprocessing as mp
import os
import signal
import threading
import time
import traceback
from contextlib import contextmanager
from pathlib import Path

import numpy as np

from gso_msgs_py.files import atomic_file
from gso_msgs_py.stops import STOP_SIGNALS, StopFlag, die_with, on_stop

from .runner import run, window_tag
from .scenario import Scenario

EXAMPLE_SEED = 0


def gamma_key(gamma: float) -> str:
    """The text of a gamma in file names and tables: repr, so 0.1 and 0.1000001 differ;
    -0.0 is 0."""
    return repr(float(gamma) + 0.0)


def run_id(gamma: float, seed: int) -> str:
    return f"g{gamma_key(gamma)}_s{int(seed)}"


def write_json(path: Path, doc: dict) -> None:
    """Whole or not at all (files.atomic_file); a symlink found there is replaced, never
    written through (a link we did not make could point anywhere)."""
    with atomic_file(path, "w", follow_symlinks=False) as f:
        json.dump(doc, f, indent=1)


def compute(job) -> dict:
    """One run, without touching any file (so it can run anywhere: a local worker
    process or a Ray task on another machine). Returns what `store` writes."""
    scenario, gamma, seed = job
    rid = run_id(gamma, seed)
    try:
        sc = scenario.with_overrides(gamma=gamma, seed=seed)
        res = run(sc, record=(seed == EXAMPLE_SEED))
        example = None
        if res.trajectory is not None:
            tr = res.trajectory
            example = {"position": tr.position[::10], "y": tr.y[::10], "dt": tr.dt * 10}
        return {"id": rid, "ok": True, "example": example, "run": {
            "scenario": sc.name, "fingerprint": scenario.fingerprint(),
            "gamma": gamma, "seed": seed, "minutes": res.minutes,
            "wall_seconds": res.wall_seconds, "summary": res.summary,
            "counters": res.counters}}
    except Exception as exc:  # reported, the others go on
        return failure(gamma, seed, repr(exc), traceback.format_exc())


def failure(gamma: float, seed: int, error: str, trace: str = "") -> dict:
    return {"id": run_id(gamma, seed), "ok": False,
            "error": {"gamma": gamma, "seed": seed, "error": error, "traceback": trace}}


def store(runs_dir: Path, result: dict) -> None:
    """Write one run's result (by the driver, the moment it arrives): the run file
    last, so a run counts as done only with its example trajectory written."""
    rid = result["id"]
    if not result["ok"]:
        write_json(runs_dir / f"{rid}.error.json", result["error"])
        return
    if result["example"] is not None:
        with atomic_file(runs_dir / f"{rid}.npz", "wb", follow_symlinks=False) as f:
            np.savez_compressed(f, **result["example"])
    write_json(runs_dir / f"{rid}.json", result["run"])
    (runs_dir / f"{rid}.error.json").unlink(missing_ok=True)


BACKENDS = ("local", "ray")
MAX_SEED = 2**31 - 1  # (scenario.MAX_SEED: the generators' range)
MAX_RUNS = 1_000_000  # runs in one sweep: its job list is built at once


def check_size(gammas: list[float], seeds: int) -> None:
    """ValueError with the reason for a sweep no run table can hold."""
    if not isinstance(seeds, int) or isinstance(seeds, bool) or not 1 <= seeds <= MAX_SEED + 1:
        raise ValueError(f"seeds must be an integer in 1..{MAX_SEED + 1} (seeds 0..N-1), "
                         f"got {seeds!r}")
    if len(gammas) * seeds > MAX_RUNS:
        raise ValueError(f"{len(gammas)} gammas x {seeds} seeds = {len(gammas) * seeds} runs, "
                         f"more than {MAX_RUNS} in one sweep")


class Unwritten(OSError):
    """Runs that finished but could not be written to the sweep's folder; `kept` is where
    they were written instead."""

    def __init__(self, count: int, reason: str, kept: Path):
        super().__init__(f"{count} finished run(s) could not be written ({reason}); they are "
                         f"kept in {kept}: copy them into the sweep's runs/ and rerun")
        self.kept = kept


def usable_cores() -> int:
    """The cores this process may run on (its affinity; the machine's count elsewhere)."""
    try:
        return len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        return os.cpu_count() or 1


OUTPUTS = ("sweep.json", "runs.csv", "figure.png")  # what a sweep writes beside runs/


def control_scenario(scenario: Scenario, doc: dict, gamma: float) -> Scenario:
    """The control of a reward sweep's runs at `gamma`: no reward, and eps_C (the rate of
    the C and h updates, which the reward scales by rho = clip(1 - gamma tanh r, 0.01, 2)
    at every step) following the rewarded runs' mean rho: over the seeds, per report
    window of the scenario (its `windows`; without: one mean over the run). It learns as
    much faster or slower as the rewarded runs did, when they did, without the reward
    choosing when; what the reward does beyond that is its own effect."""
    per = next((v for k, v in doc["per_gamma"].items() if float(k) == gamma), None)
    if per is None or "reward_factor" not in per:
        raise ValueError(f"{scenario.name}: no rewarded runs at gamma {gamma:g} with a "
                         "reward_factor to make the control from")
    eps_c = float(scenario.controller.get("eps_c", 0.1))
    w = scenario.windows
    keys = [(a, "reward_factor" + window_tag(a, b)) for a, b in zip(w, w[1:], strict=False)]
    if keys and all(k in per for _, k in keys):
        schedule = tuple((a, eps_c * float(per[k]["mean"])) for a, k in keys)
    else:
        schedule = ((0.0, eps_c * float(per["reward_factor"]["mean"])),)
    factors = ", ".join(f"{e / eps_c:.2f}" for _, e in schedule)
    return dataclasses.replace(
        scenario, name=f"{scenario.name}_control", teacher="none", teacher_params={},
        title=f"{scenario.title or scenario.name}: control of gamma {gamma:g} (no reward; "
        f"eps_C x {factors})", eps_c_schedule=schedule,
        controller={**scenario.controller, "eps_c": schedule[0][1], "gamma": 0.0})


def sweep(scenario: Scenario, gammas: list[float], seeds: int, out: Path,
          workers: int | None = None, show_progress: bool = True, backend: str = "local",
          address: str | None = None) -> dict:
    """Run every (gamma, seed) of this sweep not yet done; then aggregate its runs.
    backend "local": a pool of `workers` processes on this machine; "ray": tasks on a Ray
    cluster (`address`, e.g. "auto" or "ray://head:10001"; none: a local Ray instance with
    `workers` CPUs). Both give the same files, bit for bit but for the wall times."""
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    gammas = sorted({float(g) + 0.0 for g in gammas})  # each gamma once; -0.0 is 0
    check_size(gammas, seeds)
    runs_dir = out / "runs"
    for folder in (out, runs_dir):
        if folder.exists() and not folder.is_dir():
            raise ValueError(f"{folder} is a file, not a sweep folder: use another --out")
    for name in OUTPUTS:  # refused before the runs, not after them
        if (out / name).is_dir():
            raise ValueError(f"{out / name} is a folder where the sweep writes its {name}: "
                             "move it away or use another --out")
    if backend == "ray" and address:
        _reachable(address)  # (before the progress bar: one line, nothing else)
    runs_dir.mkdir(parents=True, exist_ok=True)
    done, ignored = runs_of(out, scenario, gammas, seeds)
    other = [i for i in ignored if i.endswith(OTHER_SET)]
    if other:
        raise ValueError(f"{out} holds runs of another scenario or parameter set "
                         f"({other[0].split(':')[0]}, ...): use another --out")
    todo = [(scenario, g, s) for g in gammas for s in range(seeds) if (g, s) not in done]
    # more processes than cores only adds memory (each one its robot and record: 1000
    # workers asked for on 2 cores would fill the machine)
    workers = min(workers or usable_cores(), usable_cores())  # (unused with an address)
    failures = []
    t0 = time.perf_counter()
    if todo:
        from tqdm import tqdm
        # no monitor thread: the local backend forks its workers after this line, and a
        # thread (holding a lock at the fork) is what makes a forked child hang
        tqdm.monitor_interval = 0
        bar = tqdm(total=len(todo), desc=f"{scenario.name}", unit="run",
                   disable=not show_progress)
        results = (_local_results(todo, workers) if backend == "local"
                   else _ray_results(todo, workers, address))
        unwritten, reason = [], ""
        for result in results:
            try:
                store(runs_dir, result)
            except OSError as exc:  # (e.g. runs/ made read-only): the run is kept, below
                if not unwritten:
                    bar.write(f"cannot write to {runs_dir}: {exc.strerror or exc}; finished "
                              "runs are kept elsewhere")
                unwritten.append(result)
                reason = exc.strerror or str(exc)
            bar.update(1)
            if not result["ok"]:
                failures.append((result["id"], result["error"]["error"]))
                bar.write(f"run {result['id']} failed: {result['error']['error']}")
        bar.close()
        if unwritten:
            raise Unwritten(len(unwritten), reason, _keep_elsewhere(unwritten))
    doc = aggregate(out, scenario, gammas, seeds)
    doc["backend"] = backend
    doc["wall_seconds_this_call"] = time.perf_counter() - t0
    doc["failed"] = [{"run": r, "error": e} for r, e in failures]
    doc["ignored_files"] = ignored
    write_json(out / "sweep.json", doc)
    return doc


def _keep_elsewhere(results: list[dict]) -> Path:
    """Finished runs written to a new folder of the system's temporary directory."""
    import tempfile
    kept = Path(tempfile.mkdtemp(prefix="gso-sweep-runs-"))
    for result in results:
        store(kept, result)
    return kept


def _local_results(todo, workers):
    ctx = mp.get_context("spawn" if os.environ.get("GSO_SPAWN") else "fork")
    with ctx.Pool(min(workers, len(todo)), initializer=_worker_signals,
                  initargs=(os.getpid(),)) as pool:
        yield from pool.imap_unordered(compute, todo)


def _worker_signals(driver: int) -> None:
    """At a pool worker's start: only the driver handles a stop. Ctrl-C and a closed
    terminal (SIGINT, SIGHUP to the whole process group) are ignored here - the driver
    then ends the pool - and SIGTERM, with which the pool ends its workers, ends a worker
    at once. (Inherited, the driver's handler raised KeyboardInterrupt, which a worker
    can swallow - in a finalizer - and then wait for a task for ever: a sweep hung so
    after its last run, the driver joining that worker.)"""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGHUP, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_DFL)
    die_with(driver, signal.SIGKILL)  # a driver killed by SIGKILL must not leave its
    # workers computing


RAY_MAX_RETRIES = 3  # a task whose worker or node dies is run again, up to this often


def _ray_results(todo, workers, address):
    """Results as the tasks finish. Ray reruns a task whose worker process or node is
    lost (RAY_MAX_RETRIES); a task lost for good is a failed run (reported, its error
    file written), never a stopped sweep."""
    try:
        import ray
    except ImportError:
        raise ValueError("--backend ray needs Ray (pip install 'ray==2.60.0')") from None
    started_here = not ray.is_initialized()
    if started_here:
        # No address: a new local instance of our own, loopback only ("local": never the
        # cluster RAY_ADDRESS or /tmp/ray/ray_current_cluster names, which Ray would join)
        options = {"address": address} if address else {
            "address": "local", "num_cpus": workers, "include_dashboard": False,
            "_node_ip_address": "127.0.0.1"}
        ray.init(**options, log_to_driver=False, configure_logging=False)
    task = ray.remote(num_cpus=1, max_retries=RAY_MAX_RETRIES)(compute)
    try:
        pending = {task.remote(job): job for job in todo}
        while pending:
            ready, _ = ray.wait(list(pending), num_returns=1)
            ref = ready[0]
            job = pending.pop(ref)
            try:
                yield ray.get(ref)
            except Exception as exc:  # lost for good (after the retries)
                yield failure(job[1], job[2], f"lost on the Ray cluster after "
                              f"{RAY_MAX_RETRIES} retries: {type(exc).__name__}: {exc}")
    finally:
        # An interrupted sweep leaves nothing running. The driver's disconnect ends its
        # Ray job, and the cluster ends the job's workers, so a Ray connection of our own
        # is only shut down: ray.cancel() of a task whose reply is just arriving can abort
        # the driver inside Ray (a RAY_CHECK on the owner's task table, ray-project/ray
        # #54260, #54846; seen once in CI with Ray 2.60). Only in a caller's own Ray
        # session, which must go on, are the tasks cancelled one by one.
        if started_here:
            with _stops_deferred():
                ray.shutdown()
        else:
            for ref in list(pending):
                ray.cancel(ref, force=True)


RAY_CONNECT_TIMEOUT = 10.0  # s: a cluster's head answers at once, or is not there


def _reachable(address: str) -> None:
    """ValueError with the reason unless a Ray head listens at `address` (host:port or
    ray://host:port; "auto" is Ray's to resolve): Ray itself waits for an unreachable head
    for minutes without a word."""
    import socket
    if address == "auto":
        return
    hostport = address.removeprefix("ray://").rstrip("/")
    host, _, port = hostport.rpartition(":")
    if not host or not port.isdigit():
        raise ValueError(f"--address must be host:port, ray://host:port or auto, got "
                         f"{address!r}")
    try:
        socket.create_connection((host, int(port)), timeout=RAY_CONNECT_TIMEOUT).close()
    except OSError as exc:
        raise ValueError(f"no Ray cluster at {address}: {exc.strerror or exc} (is `ray start "
                         f"--head` running there?)") from None


@contextmanager
def _stops_deferred():
    """A stop (Ctrl-C, SIGTERM, SIGHUP) that comes while this block runs waits for its
    end, then takes effect as usual. For ray.shutdown(): a KeyboardInterrupt inside it
    left Ray half shut down, and the driver then exited with 1 (seen when Ctrl-C came
    at a sweep's end)."""
    if threading.current_thread() is not threading.main_thread() or \
            any(signal.getsignal(sig) is None for sig in STOP_SIGNALS):
        # handlers belong to the main thread; one set outside Python could not be put back
        yield
        return
    came = StopFlag()
    before = on_stop(came)
    try:
        yield
    finally:
        for sig, handler in before.items():
            signal.signal(sig, handler)
        for sig in dict.fromkeys(came.signals):  # each kind once, in order
            signal.raise_signal(sig)  # to the handler that is back in place


OTHER_SET = "a run of another scenario or parameter set"
RUN_KEYS = {"scenario": str, "fingerprint": str, "gamma": float, "seed": int,
            "minutes": float, "wall_seconds": float, "summary": dict}


def _valid_run(doc) -> bool:
    if not isinstance(doc, dict):
        return False
    for key, kind in RUN_KEYS.items():
        value = doc.get(key)
        if kind is float:
            ok = isinstance(value, (int, float)) and not isinstance(value, bool)
        else:
            ok = isinstance(value, kind) and not (kind is int and isinstance(value, bool))
        if not ok:
            return False
    return True


def runs_of(out: Path, scenario: Scenario, gammas: list[float],
            seeds: int) -> tuple[dict[tuple[float, int], dict], list[str]]:
    """The finished runs of this sweep by (gamma, seed), and the run files in the
    folder that are not (with the reason)."""
    wanted = {gamma_key(g): float(g) + 0.0 for g in gammas}
    fingerprint = scenario.fingerprint()
    done, ignored = {}, []
    for p in sorted((out / "runs").glob("g*_s*.json")):
        if p.name.endswith(".error.json"):
            continue
        try:
            doc = json.loads(p.read_text())
        except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
            ignored.append(f"{p.name}: unreadable ({type(exc).__name__})")
            continue
        if not _valid_run(doc):
            ignored.append(f"{p.name}: not a run file of this program")
        elif p.name != f"{run_id(doc['gamma'], doc['seed'])}.json":
            ignored.append(f"{p.name}: its content is run {run_id(doc['gamma'], doc['seed'])}")
        elif doc["scenario"] != scenario.name or doc["fingerprint"] != fingerprint:
            ignored.append(f"{p.name}: {OTHER_SET}")
        elif gamma_key(doc["gamma"]) not in wanted or not 0 <= doc["seed"] < seeds:
            ignored.append(f"{p.name}: gamma or seed not in this sweep")
        else:
            done[(wanted[gamma_key(doc["gamma"])], doc["seed"])] = doc
    return done, ignored


def flat(summary: dict, prefix: str = "") -> dict:
    """Summary as table columns: lists spread into numbered columns (share_per_axis ->
    share_axis1, share_axis2, ...; other lists: <key>_1, ...), dicts into <key>_<sub>;
    nothing is dropped."""
    row = {}
    for key, value in summary.items():
        name = prefix + key
        if isinstance(value, dict):
            row.update(flat(value, f"{name}_"))
        elif isinstance(value, (list, tuple)):
            stem = name.replace("_per_axis", "_axis") if "_per_axis" in name else f"{name}_"
            for i, v in enumerate(value):
                row[f"{stem}{i + 1}"] = v
        else:
            row[name] = value
    return row


def aggregate(out: Path, scenario: Scenario, gammas: list[float], seeds: int) -> dict:
    """runs.csv and the per-gamma statistics of this sweep's runs (see runs_of)."""
    done, _ = runs_of(out, scenario, gammas, seeds)
    runs = [done[k] for k in sorted(done)]
    rows = [{"gamma": r["gamma"], "seed": r["seed"], "minutes": r["minutes"],
             **flat(r["summary"])} for r in runs]
    if rows:
        keys = list(dict.fromkeys(k for row in rows for k in row))
        with atomic_file(out / "runs.csv", "w", follow_symlinks=False) as f:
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
        per_gamma[gamma_key(g)] = stats
    return {"scenario": scenario.name, "fingerprint": scenario.fingerprint(),
            "duration_s": scenario.duration, "gammas": [float(g) for g in gammas],
            "seeds": seeds,
            "total_runs": len(rows),
            "simulated_hours": float(sum(r["minutes"] for r in rows) / 60.0),
            "run_wall_seconds": float(sum(r["wall_seconds"] for r in runs)),
            "per_gamma": per_gamma}
