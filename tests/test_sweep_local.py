"""The local sweep backend's worker processes leave stopping to the driver: real
processes, a real (short) sweep."""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from processes import children
from test_sweep_ray import cli, interrupt_after_runs

from gso_experiments.sweep import usable_cores

pytestmark = pytest.mark.timeout(180)
POOL = min(2, usable_cores())  # the sweeps' --workers 2, on the cores there are
SIG_BIT = {name: 1 << (int(getattr(signal, name)) - 1) for name in ("SIGHUP", "SIGINT", "SIGTERM")}


def signal_masks(pid: int) -> dict[str, int]:
    fields = dict(line.split(":\t", 1) for line in
                  Path(f"/proc/{pid}/status").read_text().splitlines() if ":\t" in line)
    return {k: int(fields[k], 16) for k in ("SigIgn", "SigCgt")}


def test_workers_ignore_ctrl_c_and_die_by_the_pools_sigterm(tmp_path):
    """A worker that inherited the driver's SIGTERM handler could swallow the
    KeyboardInterrupt it raises and wait for a task for ever: a finished sweep then hung
    in the pool's join. Workers now ignore SIGINT/SIGHUP (the driver handles a stop) and
    keep SIGTERM's default action."""
    proc = cli(tmp_path, minutes=1.0, seeds=3)  # 6 runs on 2 workers
    workers, deadline = [], time.monotonic() + 90
    while len(workers) < POOL and time.monotonic() < deadline:
        workers = children(proc.pid)
        time.sleep(0.05)
    assert len(workers) == POOL, workers
    for pid in workers:
        masks = signal_masks(pid)
        assert masks["SigIgn"] & SIG_BIT["SIGINT"] and masks["SigIgn"] & SIG_BIT["SIGHUP"]
        assert not masks["SigCgt"] & SIG_BIT["SIGTERM"], "a worker must not catch SIGTERM"
    interrupt_after_runs(proc, tmp_path, runs=1)  # Ctrl-C, to the driver only: it ends the pool
    assert not [pid for pid in workers if Path(f"/proc/{pid}").exists()
                and "Z" not in Path(f"/proc/{pid}/stat").read_text().split()[2]]


def test_a_stop_during_a_deferred_block_takes_effect_after_it():
    """Ray's shutdown runs in such a block: a Ctrl-C (or SIGTERM, SIGHUP) in the middle
    waited for its end (a KeyboardInterrupt inside left Ray half shut down: exit 1)."""
    from gso_experiments.sweep import _stops_deferred
    steps = []
    with pytest.raises(KeyboardInterrupt):
        with _stops_deferred():
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(0.05)  # the handler would have run by now
            steps.append("block ended")
    assert steps == ["block ended"]
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_a_file_is_written_whole_or_not_at_all(tmp_path):
    from gso_msgs_py.files import atomic_file  # (sweep files, figures, state files)
    target = tmp_path / "runs.csv"
    target.write_text("old\n")
    with pytest.raises(KeyboardInterrupt):
        with atomic_file(target, "w") as f:
            f.write("half of the new")
            raise KeyboardInterrupt  # Ctrl-C mid-write
    assert target.read_text() == "old\n"
    assert [p.name for p in tmp_path.iterdir()] == ["runs.csv"]  # no temporary left
    with atomic_file(target, "w") as f:
        f.write("new\n")
    assert target.read_text() == "new\n" and len(list(tmp_path.iterdir())) == 1
    # the mode a new file gets (not mkstemp's 0600): 0666 less the umask (it was always
    # 0644, also under umask 077, while the .mcap, .db3 and logs respected it)
    for mask, mode in ((0o022, 0o644), (0o077, 0o600), (0o002, 0o664)):
        old = os.umask(mask)
        try:
            with atomic_file(target, "w") as f:
                f.write("new\n")
        finally:
            os.umask(old)
        assert target.stat().st_mode & 0o777 == mode, (oct(mask), oct(target.stat().st_mode))


def test_a_sweep_killed_by_sigkill_takes_its_workers_with_it(tmp_path):
    """(Workers of a SIGKILLed driver computed on for 42 s, their results lost.)"""
    proc = cli(tmp_path, minutes=1.0, seeds=3)
    workers, deadline = [], time.monotonic() + 90
    while len(workers) < POOL and time.monotonic() < deadline:
        workers = children(proc.pid)
        time.sleep(0.05)
    assert len(workers) == POOL, workers
    time.sleep(1.0)  # computing
    proc.kill()
    proc.wait(10)
    deadline = time.monotonic() + 5
    while any(Path(f"/proc/{p}").exists() for p in workers) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert not [p for p in workers if Path(f"/proc/{p}").exists()]


def test_a_run_file_that_is_a_symlink_is_replaced_never_written_through(tmp_path):
    out = tmp_path / "sweep"
    (out / "runs").mkdir(parents=True)
    notes = tmp_path / "notes.txt"
    notes.write_text("my notes")
    link = out / "runs" / "g0.1_s0.json"
    link.symlink_to(Path("../..") / "notes.txt")
    proc = cli(out, minutes=0.05, seeds=1)
    log, _ = proc.communicate(timeout=120)
    assert proc.returncode == 0, log
    assert notes.read_text() == "my notes"
    assert not link.is_symlink() and '"gamma": 0.1' in link.read_text()


def immutable(path: Path, on: bool) -> bool:
    """Make a folder unwritable even for root (chattr +i), or writable again; False where
    that cannot be done here."""
    import subprocess
    if os.geteuid() != 0:
        path.chmod(0o555 if on else 0o755)
        return True
    res = subprocess.run(["chattr", "+i" if on else "-i", str(path)], capture_output=True)
    return res.returncode == 0


def test_runs_finished_while_the_folder_is_unwritable_are_kept_elsewhere(tmp_path):
    import shutil
    proc = cli(tmp_path, minutes=0.5, seeds=3)  # 6 runs
    deadline = time.monotonic() + 120
    while not list((tmp_path / "runs").glob("g*.json")) and time.monotonic() < deadline:
        time.sleep(0.05)
    if not immutable(tmp_path / "runs", True):
        proc.kill()
        pytest.skip("cannot make a folder unwritable here (chattr)")
    try:
        log, _ = proc.communicate(timeout=150)
    finally:
        immutable(tmp_path / "runs", False)
    assert proc.returncode == 1, log
    assert "Traceback" not in log
    kept = Path(log.split("kept in ")[1].split(":")[0])
    try:
        written = {p.name for p in (tmp_path / "runs").glob("g*_s*.json")}
        elsewhere = {p.name for p in kept.glob("g*_s*.json")}
        assert written and elsewhere and not written & elsewhere
        assert len(written | elsewhere) == 6  # nothing lost
    finally:
        shutil.rmtree(kept)


@pytest.mark.parametrize("what", ["out_is_a_file", "sweep_json_is_a_folder", "runs_csv_is_a_folder",
                                  "run_file_is_a_folder", "seeds_out_of_range", "too_many_runs"])
def test_impossible_sweeps_are_one_line_errors(tmp_path, what):
    import subprocess
    import sys
    out = tmp_path / "sweep"
    seeds = 1
    if what == "out_is_a_file":
        out.write_text("a file")
    elif what in ("sweep_json_is_a_folder", "runs_csv_is_a_folder"):
        (out / ("sweep.json" if what == "sweep_json_is_a_folder" else "runs.csv")).mkdir(
            parents=True)
    elif what == "run_file_is_a_folder":
        (out / "runs" / "g0.1_s0.json").mkdir(parents=True)
    elif what == "seeds_out_of_range":
        seeds = 3_000_000_000
    else:
        seeds = 100_000_000
    res = subprocess.run([sys.executable, "-m", "gso_experiments", "sweep",
                          "twowheeled_cross_motor", "--gammas", "0", "0.1", "--seeds", str(seeds),
                          "--minutes", "0.05", "--workers", "1", "--out", str(out)],
                         capture_output=True, text=True, timeout=120)
    assert res.returncode in (1, 2), res.stderr
    lines = [line for line in res.stderr.splitlines() if line.startswith("sweep:")]
    assert len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    if what.endswith("_is_a_folder") and what != "run_file_is_a_folder":
        assert not list(out.glob("runs/g*")), "refused only after computing the runs"


def test_more_workers_than_cores_are_not_started(tmp_path):
    """(`--workers 1000` forked a process per run: each holds its robot and record, and a
    big sweep filled the machine's memory.)"""
    from gso_experiments.sweep import usable_cores
    proc = cli(tmp_path, "--workers", "1000", minutes=0.3, seeds=4)  # 8 runs
    most, deadline = 0, time.monotonic() + 120
    while proc.poll() is None and time.monotonic() < deadline:
        most = max(most, len(children(proc.pid)))
        time.sleep(0.02)
    log = proc.communicate(timeout=120)[0]
    assert proc.returncode == 0, log
    assert f"sweep: --workers 1000, but {usable_cores()} cores here" in log
    assert 0 < most <= usable_cores(), most
