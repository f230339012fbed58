"""Command line of the experiments (no ROS graph needed):

    ros2 run gso_experiments experiment <scenario> [--gamma G] [--seed S] [--minutes M] [--out DIR]
    ros2 run gso_experiments sweep <scenario> --gammas 0 0.01 0.1 --seeds 5 [--workers K]
    python -m gso_experiments experiment|sweep|figures ...

Results go to `out/` (see sweep.py for the folder layout); every command prints
where it wrote.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

from gso_msgs_py.stops import on_stop, raise_interrupt
from gso_sim_bridge import ode_lib
from gso_sim_bridge.errors import PhysicsDiverged
from gso_sim_bridge.ode_lib import OdeUnavailable

from .scenario import check_overrides, load_scenario, scenario_names

DEFAULT_OUT = Path("out")


def _scenario_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("scenario", help=f"name in params/ ({', '.join(scenario_names())}) "
                                    "or a path to a params file")
    p.add_argument("--physics", choices=("mujoco", "ode"),
                   help="physics engine (default: the params file's, else mujoco); ode: "
                   "libode, the robots as LpzRobots builds them")


def experiment_main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="experiment", description="one in-process run")
    _scenario_arg(p)
    p.add_argument("--gamma", type=float, help="guidance factor (default: the params file)")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--minutes", type=float, help="simulated minutes (default: the protocol)")
    p.add_argument("--out", type=Path, default=DEFAULT_OUT / "runs")
    a = p.parse_args(argv)
    from .runner import run
    from .sweep import run_id, write_json
    try:
        sc = load_scenario(a.scenario).with_overrides(gamma=a.gamma, minutes=a.minutes,
                                                      seed=a.seed, physics=a.physics)
        res = run(sc, record=False)
    except (FileNotFoundError, ValueError, OdeUnavailable, PhysicsDiverged) as exc:
        print(f"experiment: {exc}", file=sys.stderr)
        return 2
    path = a.out / f"{sc.name}_{run_id(res.gamma, res.seed)}.json"
    write_json(path, {"scenario": sc.name, "gamma": res.gamma, "seed": res.seed,
                      "minutes": res.minutes, "wall_seconds": res.wall_seconds,
                      "summary": res.summary, "counters": res.counters})
    print(json.dumps(res.summary, indent=1))
    print(f"{res.minutes:g} simulated min in {res.wall_seconds:.1f} s wall "
          f"({60 * res.minutes / res.wall_seconds:.0f}x real time); summary: {path}")
    return 0


def sweep_main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="sweep", description="gamma sweep, parallel, resumable")
    _scenario_arg(p)
    p.add_argument("--gammas", type=float, nargs="+", required=True)
    p.add_argument("--seeds", type=int, default=5, help="runs per gamma (seeds 0..N-1)")
    p.add_argument("--minutes", type=float, help="simulated minutes per run")
    p.add_argument("--workers", type=int, help="worker processes (default and at most: the "
                   "cores here; a cluster, --address, runs as many tasks as it has CPUs)")
    p.add_argument("--out", type=Path, help="default: out/sweeps/<scenario>")
    p.add_argument("--backend", choices=("local", "ray"), default="local",
                   help="local: a process pool here (default); ray: tasks on a Ray cluster")
    p.add_argument("--address", help="Ray cluster to join (e.g. auto, ray://head:10001); "
                   "default: start a local Ray instance with --workers CPUs")
    p.add_argument("--no-control", action="store_true",
                   help="reward scenarios: do not run the control (for each gamma > 0 "
                   "unrewarded runs, same seeds, eps_C times the rewarded runs' mean reward "
                   "factor: what the reward does beyond learning faster or slower), written "
                   "to <out>/control_g<gamma>")
    a = p.parse_args(argv)
    from .figures import plot_sweep
    from .sweep import control_scenario, sweep
    try:
        if a.seeds < 1 or (a.workers is not None and a.workers < 1):
            raise ValueError(f"--seeds and --workers must be >= 1, got {a.seeds}, {a.workers}")
        for g in a.gammas:
            check_overrides(gamma=g)
        sc = load_scenario(a.scenario).with_overrides(minutes=a.minutes, physics=a.physics)
        from .runner import check_record_fits
        check_record_fits(sc)
        if sc.physics == "ode":
            ode_lib.load()  # one line naming the package where libode is missing
    except (FileNotFoundError, ValueError, OdeUnavailable) as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2
    out = a.out or DEFAULT_OUT / "sweeps" / (sc.name + ("" if sc.physics == "mujoco"
                                                         else f"_{sc.physics}"))

    from .sweep import usable_cores
    if a.workers and a.workers > usable_cores() and not a.address:
        print(f"sweep: --workers {a.workers}, but {usable_cores()} cores here: "
              f"{usable_cores()} worker processes", file=sys.stderr)
    on_stop(raise_interrupt)  # SIGTERM, SIGHUP (a closed terminal): as Ctrl-C
    try:
        if a.address and a.backend != "ray":
            raise ValueError("--address needs --backend ray")
        doc = sweep(sc, a.gammas, a.seeds, out, workers=a.workers, backend=a.backend,
                    address=a.address)
        figure = plot_sweep(out, sc)
        controls = []
        if sc.teacher == "reward_teacher" and not a.no_control:
            for g in sorted({float(g) for g in a.gammas if g > 0}):
                ctl_sc = control_scenario(sc, doc, g)
                ctl_out = out / f"control_g{g:g}"
                ctl_doc = sweep(ctl_sc, [0.0], a.seeds, ctl_out, workers=a.workers,
                                backend=a.backend, address=a.address)
                plot_sweep(ctl_out, ctl_sc)
                doc["failed"] += ctl_doc["failed"]
                controls.append(f"{ctl_out} (eps_c " + ", ".join(
                    f"{e:.4g}" for _, e in ctl_sc.eps_c_schedule) + ")")
    except ValueError as exc:
        print(f"sweep: {exc}", file=sys.stderr)
        return 2
    except OSError as exc:  # the sweep's folder cannot be written (Unwritten: runs kept)
        print(f"sweep: {exc.strerror + ': ' + str(exc.filename) if exc.filename else exc}",
              file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"sweep: interrupted; the finished runs are kept in {out}: run the same "
              "command again to do the rest", file=sys.stderr)
        return 130
    print(f"{doc['total_runs']} runs ({doc['simulated_hours']:.1f} simulated h) in {out}; "
          f"table {out / 'runs.csv'}, summary {out / 'sweep.json'}, figure {figure}")
    for line in controls:
        print(f"control runs: {line}")
    for f in doc["failed"]:
        print(f"FAILED {f['run']}: {f['error']}", file=sys.stderr)
    return 1 if doc["failed"] else 0


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    commands = {"experiment": experiment_main, "sweep": sweep_main,
                "figures": figures_main, "demo": demo_main}
    if not argv or argv[0] not in commands:
        print(f"usage: python -m gso_experiments {{{','.join(commands)}}} ...", file=sys.stderr)
        return 2
    return commands[argv[0]](argv[1:])


def figures_main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="figures", description="redraw a sweep's figure")
    p.add_argument("sweep_dir", type=Path)
    a = p.parse_args(argv)
    from .figures import plot_sweep
    try:
        doc = json.loads((a.sweep_dir / "sweep.json").read_text())
        scenario = load_scenario(doc["scenario"])
    except (OSError, ValueError, KeyError, TypeError) as exc:
        print(f"figures: {a.sweep_dir} holds no readable sweep.json ({exc})", file=sys.stderr)
        return 2
    print(plot_sweep(a.sweep_dir, scenario))
    return 0


def demo_main(argv=None) -> int:
    from .demo import main as demo
    return demo(argv)
