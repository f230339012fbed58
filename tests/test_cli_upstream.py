"""Our `ros2` prints what the upstream ros2cli (Jazzy) printed for the same command on the
same graph: every case of tests/data/cli/cli_cases.yaml against cli_cases.json (recorded
from the running ros2cli 0.32.2 by record_cli.py): interface show with nested types and
its comment modes, topic echo's formats and flags, node info's layout, topic type, service
call, param verbs. The graph is tests/data/cli/graph_node.py, a real node in a fresh
domain."""
from __future__ import annotations

import json
import shutil
import sys
import time

import pytest
import yaml
from conftest import REPO
from rosproc import fresh_domain, ros_env

DATA = REPO / "tests/data/cli"


@pytest.fixture(scope="module")
def graph():
    sys.path.insert(0, str(DATA))
    from record_cli import start_graph, stop_graph
    env = ros_env(fresh_domain())
    proc = start_graph(env)
    time.sleep(2.0)  # (its publishers and service up; every command also waits for them)
    yield env
    stop_graph(proc)


@pytest.mark.slow
def test_commands_print_what_upstream_ros2cli_printed(graph):
    from record_cli import run
    recorded = json.loads((DATA / "cli_cases.json").read_text())["cases"]
    cases = yaml.safe_load((DATA / "cli_cases.yaml").read_text())
    assert [c["args"] for c in cases] == [c["args"] for c in recorded], "re-record"
    ros2 = shutil.which("ros2", path=graph["PATH"])
    from concurrent.futures import ThreadPoolExecutor
    with ThreadPoolExecutor(4) as pool:  # (a command waiting for a name that is not there
        answers = list(pool.map(lambda c: run(ros2, c, graph), cases))  # waits ~3 s)
    wrong = []
    for case, want, got in zip(cases, recorded, answers, strict=True):
        if got["stdout"] != want["stdout"] or (got["rc"] == 0) != (want["rc"] == 0) or \
                got.get("stderr") != want.get("stderr"):
            wrong.append(f"ros2 {' '.join(case['args'])} (exit {want['rc']} / ours "
                         f"{got['rc']}):\n--- upstream\n{want['stdout']}"
                         f"{want.get('stderr', '')}--- ours\n{got['stdout']}"
                         f"{got.get('stderr', '')}")
    assert not wrong, f"{len(wrong)} of {len(cases)} differ:\n" + "\n".join(wrong)
