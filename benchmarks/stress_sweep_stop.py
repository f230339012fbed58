"""Stress: stop a sweep at random moments, many times; count how the driver ended.

Each round starts `python -m gso_experiments sweep` (24 short runs, 2 workers), waits for
its first finished run, then sends Ctrl-C after a random delay of 0-2 s (seeded), so the
stop falls on every phase: tasks starting, tasks returning, the last results, the Ray
shutdown, the figure. A clean stop exits 130 and keeps what was written (or 0, with its
summary line, when the sweep was done before the stop came); anything else is printed
with the end of its output.

Run: source ros_ws/activate && python benchmarks/stress_sweep_stop.py [--rounds 40]
     [--backend ray|local]
Not part of `make test` (about 10 s per round on this machine).
Measured (session 5): Ray backend, 40 rounds: with ray.cancel() at the stop 29 x 130,
9 x a Ray abort (exit 1), 2 x exit 1 after a Ctrl-C inside ray.shutdown(); now 40 x 130,
and 25 more rounds: 25 x 130, no Ray process left after any of them. Local backend, 15
rounds: 14 x 130, once done (exit 0) before the stop came.
"""
import argparse
import collections
import random
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path


def finished_runs(out: Path) -> int:
    runs = out / "runs"
    return len([p for p in runs.glob("g*_s*.json") if not p.name.endswith(".error.json")]) \
        if runs.is_dir() else 0


def ray_processes() -> list[str]:
    """Ray's processes still on this machine (raylet, GCS, workers)."""
    found = []
    for d in Path("/proc").iterdir():
        try:
            cmd = (d / "cmdline").read_bytes().replace(b"\0", b" ").decode(errors="replace")
        except OSError:
            continue
        if d.name.isdigit() and ("raylet" in cmd or "gcs_server" in cmd
                                 or cmd.startswith("ray::")):
            found.append(cmd[:60])
    return found


def one_round(out: Path, backend: str, delay: float) -> tuple[int, str]:
    proc = subprocess.Popen(
        [sys.executable, "-m", "gso_experiments", "sweep", "twowheeled_cross_motor",
         "--gammas", "0", "0.1", "--seeds", "12", "--minutes", "0.1", "--workers", "2",
         "--backend", backend, "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
        # as in a terminal, whatever this script's own SIGINT disposition is
        preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    deadline = time.monotonic() + 150
    while finished_runs(out) < 1 and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.02)
    time.sleep(delay)
    proc.send_signal(signal.SIGINT)
    log, _ = proc.communicate(timeout=120)
    return proc.returncode, log


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--rounds", type=int, default=40)
    ap.add_argument("--backend", choices=("ray", "local"), default="ray")
    ap.add_argument("--seed", type=int, default=7)
    a = ap.parse_args()
    rng = random.Random(a.seed)
    codes, leftovers = collections.Counter(), 0
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(a.rounds):
            out = Path(tmp) / f"round{i}"
            code, log = one_round(out, a.backend, rng.uniform(0.0, 2.0))
            codes[code] += 1
            left = ray_processes()
            if left:
                leftovers += 1
                print(f"round {i}: Ray processes left after the driver's exit: {left}")
            if code != 130 and not (code == 0 and " runs (" in log):
                tail = log.replace("\r", "\n").strip().splitlines()[-6:]
                print(f"round {i}: exit {code}\n  " + "\n  ".join(tail), flush=True)
            shutil.rmtree(out, ignore_errors=True)
    print(f"{a.backend} backend, {a.rounds} rounds: exit codes "
          + ", ".join(f"{c}: {n}" for c, n in sorted(codes.items()))
          + f"; rounds that left Ray processes behind: {leftovers}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
