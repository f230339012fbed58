"""Sweeps on Ray: a local Ray instance (no dashboard, 2 CPUs, loopback), real processes.
The same sweep gives the same files on both backends; an interrupted Ray sweep resumes
without recomputing a finished run; a Ray worker killed mid-run is retried by Ray; a
sweep joins a running cluster. The cluster (`ray start`, two nodes) is up for the whole
module: the local sweeps run beside it, as on a researcher's machine that has one."""
from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from processes import VAR, end, owned, parent

from gso_experiments.scenario import load_scenario
from gso_experiments.sweep import sweep

# one worker of a parallel run takes the module (its local reference sweep is made once)
pytestmark = [pytest.mark.timeout(240), pytest.mark.xdist_group("ray"), pytest.mark.ray,
              pytest.mark.slow]
SWEEP = ["twowheeled_cross_motor", "--gammas", "0", "0.1", "--workers", "2"]
MINUTES = 0.5  # a run takes ~1-2 s: seen running (to be killed, interrupted) at 50 ms polls


def cli(out: Path, *extra: str, minutes: float = 0.2, seeds: int = 2,
        env: dict | None = None) -> subprocess.Popen:
    return subprocess.Popen(
        [sys.executable, "-m", "gso_experiments", "sweep", *SWEEP, "--seeds", str(seeds),
         "--minutes", str(minutes), "--out", str(out), *extra],
        stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, start_new_session=True,
        env=env)


def finished(out: Path) -> dict[str, float]:
    """Run files written so far: name -> modification time (ns)."""
    return {p.name: p.stat().st_mtime_ns for p in (out / "runs").glob("g*_s*.json")
            if not p.name.endswith(".error.json")}


PORT = str(6400 + os.getpid() % 500)  # the GCS port of the module's cluster


def _cmdline(pid: int) -> str:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes().replace(b"\0", b" ").decode(
            errors="replace")
    except OSError:
        return ""


def in_cluster(pid: int) -> bool:
    """A process of the module's cluster: it, or the raylet or GCS it descends from, names
    the cluster's port (Ray retitles its agents and workers - 'ray::DashboardAgent' - over
    their command line and environment, so those alone say nothing)."""
    mark = re.compile(rf"[:=]{PORT}\b")
    while pid is not None and pid > 1:
        if mark.search(_cmdline(pid)):
            return True
        pid = parent(pid)
    return False


def ray_processes(cluster: bool | None = False) -> dict[int, str]:
    """pid -> command line of the Ray processes of this test run (raylet, GCS, workers:
    they carry the run's token; another user's Ray on the machine is not looked at): of
    the local instances (cluster=False), of the module's cluster (True), or all (None)."""
    found = {}
    for pid in owned(os.environ[VAR], exclude=(os.getpid(),)):
        text = _cmdline(pid)
        if ("raylet" in text or "gcs_server" in text or text.startswith("ray::")) and \
                cluster in (None, in_cluster(pid)):
            found[pid] = text
    return found


def tasks_running(cluster: bool) -> list[int]:
    return [pid for pid, cmd in ray_processes(cluster).items() if cmd.startswith("ray::compute")]


def interrupt_after_runs(proc: subprocess.Popen, out: Path, runs: int = 2) -> dict[str, float]:
    """Ctrl-C (to the driver) once `runs` runs are written: the sweep stops (exit 130),
    the runs kept."""
    deadline = time.monotonic() + 150
    while len(finished(out)) < runs and time.monotonic() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGINT)
    log, _ = proc.communicate(timeout=60)
    kept = finished(out)
    assert proc.returncode == 130 and "run the same command again" in log, log
    assert runs <= len(kept) < 6, kept  # some runs done, not all
    return kept


@pytest.fixture(scope="module")
def cluster():
    """`ray start --head` and a second node joining it (both on this machine, loopback):
    the cluster a researcher runs, in small; yields its address and environment."""
    # on one machine, loopback: no token (a real cluster keeps Ray's token auth, see
    # docs/ray.md)
    env = dict(os.environ, RAY_ADDRESS="", RAY_AUTH_MODE="disabled")
    common = ["--num-cpus", "1", "--node-ip-address", "127.0.0.1", "--disable-usage-stats"]
    ray_cli = str(Path(sys.executable).with_name("ray"))
    try:
        subprocess.run([ray_cli, "start", "--head", "--port", PORT, "--include-dashboard",
                        "false", *common], env=env, check=True, capture_output=True,
                       timeout=120)
        subprocess.run([ray_cli, "start", "--address", f"127.0.0.1:{PORT}", *common], env=env,
                       check=True, capture_output=True, timeout=120)
        assert ray_processes(cluster=True) and not ray_processes(cluster=False)  # told apart
        yield f"127.0.0.1:{PORT}", env
    finally:
        # (not `ray stop`: it ends every Ray of the user on the machine, ours or not) all
        # that `ray start` left of ours: raylets, GCS, and their monitors and agents
        end(owned(os.environ[VAR], exclude=(os.getpid(),)))
    # (a raylet the driver's ray.shutdown() has told to end may take a moment: bounded)
    deadline = time.monotonic() + 30
    while ray_processes(None) and time.monotonic() < deadline:
        end(list(ray_processes(None)), grace=1.0)
    assert not ray_processes(None)


@pytest.fixture(scope="module")
def local_reference(tmp_path_factory) -> Path:
    """The sweep on the default local backend: the files every Ray run must match."""
    out = tmp_path_factory.mktemp("local")
    proc = cli(out, minutes=MINUTES, seeds=3)
    log, _ = proc.communicate(timeout=200)
    assert proc.returncode == 0, log
    return out


def same_results(a: Path, b: Path) -> None:
    assert (a / "runs.csv").read_bytes() == (b / "runs.csv").read_bytes()
    for npz in (a / "runs").glob("*.npz"):
        x, y = np.load(npz), np.load(b / "runs" / npz.name)
        assert all(np.array_equal(x[k], y[k]) for k in x.files)


def kill_a_running_task(proc: subprocess.Popen) -> None:
    """SIGKILL to the process of a Ray task of the running local sweep (its worker is
    lost)."""
    victim, deadline = None, time.monotonic() + 150
    while victim is None and time.monotonic() < deadline and proc.poll() is None:
        busy = tasks_running(cluster=False)
        victim = busy[0] if busy else None
        time.sleep(0.05)
    assert victim is not None, "no Ray task process seen"
    os.kill(victim, signal.SIGKILL)


def test_interrupted_ray_sweep_resumes_retries_a_killed_worker_and_matches_bit_for_bit(
        cluster, local_reference, tmp_path):
    """Ctrl-C after two runs: the local Ray instance is gone with the driver, the runs
    kept. The same command again computes only the rest, with one of its Ray task
    processes SIGKILLed on the way (Ray retries it): the files equal the local backend's
    bit for bit. (Two Ray starts, not one per claim: each costs ~10 s of both cores.)
    Without --address a sweep starts its own instance, never the cluster that `ray start`
    recorded in /tmp/ray/ray_current_cluster (that record outlives a killed head, and Ray
    then refused every later local sweep: "When connecting to an existing cluster,
    num_cpus and num_gpus must not be provided"): the cluster is up meanwhile."""
    proc = cli(tmp_path, "--backend", "ray", minutes=MINUTES, seeds=3)
    first = interrupt_after_runs(proc, tmp_path)
    assert not ray_processes(), "the local Ray instance must be gone with the driver"
    proc = cli(tmp_path, "--backend", "ray", minutes=MINUTES, seeds=3)
    kill_a_running_task(proc)
    log, _ = proc.communicate(timeout=200)
    assert proc.returncode == 0, log
    after = finished(tmp_path)
    assert len(after) == 6
    assert all(after[name] == mtime for name, mtime in first.items())  # never recomputed
    assert not list((tmp_path / "runs").glob("*.error.json"))
    same_results(local_reference, tmp_path)
    assert json.loads((tmp_path / "sweep.json").read_text())["backend"] == "ray"
    assert not ray_processes(), "the local Ray instance must be gone with the sweep"


def test_unknown_backend_is_refused(tmp_path):
    with pytest.raises(ValueError, match="backend must be one of"):
        sweep(load_scenario("twowheeled_cross_motor"), [0.0], 1, tmp_path, backend="dask")


def test_a_sweep_joins_a_running_cluster_of_a_head_and_a_worker_node(cluster, local_reference,
                                                                    tmp_path):
    """`sweep --backend ray --address` of the module's cluster: interrupted, its tasks end
    on the cluster; run again, it computes the rest, bit for bit the local backend's."""
    address, env = cluster
    join = ("--backend", "ray", "--address", address)
    # Ctrl-C first: the driver leaves, and the cluster (still up) ends the job's tasks
    proc = cli(tmp_path, *join, minutes=MINUTES, seeds=3, env=env)
    interrupt_after_runs(proc, tmp_path)
    deadline = time.monotonic() + 30
    while tasks_running(cluster=True) and time.monotonic() < deadline:
        time.sleep(0.1)
    assert not tasks_running(cluster=True), "the interrupted sweep's tasks still run there"
    proc = cli(tmp_path, *join, minutes=MINUTES, seeds=3, env=env)  # then the rest
    log, _ = proc.communicate(timeout=200)
    assert proc.returncode == 0, log
    same_results(local_reference, tmp_path)


def test_an_unreachable_cluster_address_is_one_line_at_once(tmp_path):
    """(`--address 127.0.0.1:1` hung at 0/1 for more than 10 minutes.)"""
    start = time.monotonic()
    proc = cli(tmp_path, "--backend", "ray", "--address", "127.0.0.1:1", minutes=0.05, seeds=1)
    log, _ = proc.communicate(timeout=60)
    assert proc.returncode == 2 and log.startswith("sweep: no Ray cluster at 127.0.0.1:1"), log
    assert len(log.strip().splitlines()) == 1 and "\r" not in log, log  # (no progress bar)
    assert "Traceback" not in log and time.monotonic() - start < 60
