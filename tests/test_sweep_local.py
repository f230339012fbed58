"""The local sweep backend's worker processes leave stopping to the driver: real
processes, a real (short) sweep."""
from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from test_sweep_ray import cli, interrupt_after_runs

pytestmark = pytest.mark.timeout(180)
SIG_BIT = {name: 1 << (int(getattr(signal, name)) - 1) for name in ("SIGHUP", "SIGINT", "SIGTERM")}


def children(pid: int) -> list[int]:
    out = []
    for d in Path("/proc").iterdir():
        try:
            stat = (d / "stat").read_text()
        except (OSError, ValueError):
            continue
        if d.name.isdigit() and int(stat.rsplit(")", 1)[1].split()[1]) == pid:
            out.append(int(d.name))
    return out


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
    while len(workers) < 2 and time.monotonic() < deadline:
        workers = children(proc.pid)
        time.sleep(0.05)
    assert len(workers) == 2, workers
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
    from gso_controller.state_file import atomic_file  # (sweep files, figures, state files)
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
    assert target.stat().st_mode & 0o777 == 0o644  # readable as any file (not mkstemp's 0600)
