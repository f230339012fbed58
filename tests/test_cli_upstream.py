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


def _bytes(number: str, unit: str) -> float:
    return float(number) * {"B": 1, "KB": 1e3, "MB": 1e6}[unit]


def test_bw_delay_and_verbose_list_measure_the_graph(graph):
    """What the recorded cases cannot hold (measurements, counts that change with every
    command's own node), in ros2topic's formats: `topic bw` gives the serialized size of
    /cli_js and about 10 of them a second, `topic delay` the age of its fixed stamp (5 s
    after the epoch), `topic list -v` its publisher."""
    import re
    import subprocess

    from rclpy.serialization import serialize_message
    from sensor_msgs.msg import JointState
    msg = JointState(name=["a", "b", ""], position=[0.5, -1.25, 3.0], velocity=[],
                     effort=[1e-9, 2.0, 1e20])  # (graph_node.py's)
    msg.header.stamp.sec, msg.header.stamp.nanosec, msg.header.frame_id = 5, 6, "base"
    size = len(serialize_message(msg))
    ros2 = shutil.which("ros2", path=graph["PATH"])

    def run(*args):
        res = subprocess.run([ros2, *args], env=graph, capture_output=True, text=True,
                             timeout=60)
        assert res.returncode == 0, res.stdout + res.stderr
        return res.stdout
    out = run("topic", "bw", "/cli_js", "--duration", "3.5")
    assert out.startswith("Subscribed to [/cli_js]\n"), out
    found = re.findall(r"([\d.]+) (B|KB|MB)/s from (\d+) messages\n\tMessage size mean: "
                       r"([\d.]+) (B|KB|MB) min: ([\d.]+) (B|KB|MB) max: ([\d.]+) (B|KB|MB)",
                       out)
    assert found, out
    rate, unit, _n, mean, mean_unit, low, low_unit, high, high_unit = found[-1]
    for value, u in ((mean, mean_unit), (low, low_unit), (high, high_unit)):
        assert abs(_bytes(value, u) - size) <= 5, (out, size)  # (KB: two decimals)
    assert 0.5 * 10 * size <= _bytes(rate, unit) <= 1.6 * 10 * size, (out, size)

    before = time.time()
    out = run("topic", "delay", "/cli_js", "--duration", "3.0")
    delays = [float(x) for x in re.findall(r"average delay: ([\d.]+)\n\tmin: [\d.]+s max: "
                                           r"[\d.]+s std dev: [\d.]+s window: \d+", out)]
    assert delays, out
    assert before - 5 - 1 <= delays[-1] <= time.time() - 5 + 1, (out, before)

    out = run("topic", "list", "-v")
    published, _, subscribed = out.partition("\nSubscribed topics:\n")
    assert published.startswith("Published topics:\n"), out
    assert " * /cli_js [sensor_msgs/msg/JointState] 1 publisher\n" in published, out
    assert "/cli_js" not in subscribed, out


def test_output_into_a_pipe_closed_early_ends_quietly(graph):
    """`ros2 topic echo /cli_js | head -1`: the reader goes, the command ends without a
    BrokenPipeError traceback (ros2cli prints one)."""
    import subprocess
    ros2 = shutil.which("ros2", path=graph["PATH"])
    proc = subprocess.Popen([ros2, "topic", "echo", "/cli_js"], env=graph,
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    try:
        assert proc.stdout.readline() == b"header:\n"
        proc.stdout.close()  # (as head does after its line)
        err = proc.stderr.read().decode()  # until it ends (a message or two later)
        assert proc.wait(timeout=30) == 1, err
        assert err == "", err
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()


def test_hz_counts_only_what_its_filter_passes(graph):
    """`topic hz --filter`: /cli_js at 10 Hz, every message passes `m.position[0] > 0`,
    none passes `< 0` (no rate is ever printed then)."""
    import re
    import subprocess
    ros2 = shutil.which("ros2", path=graph["PATH"])
    rates = {}
    for expr in ("m.position[0] > 0", "m.position[0] < 0"):
        res = subprocess.run([ros2, "topic", "hz", "/cli_js", "--filter", expr, "--duration",
                              "3.5"], env=graph, capture_output=True, text=True, timeout=60)
        assert res.returncode == 0, res.stdout + res.stderr
        rates[expr] = [float(x) for x in re.findall(r"average rate: ([\d.]+)", res.stdout)]
    assert rates["m.position[0] > 0"] and 5 <= rates["m.position[0] > 0"][-1] <= 15, rates
    assert rates["m.position[0] < 0"] == [], rates


def test_param_timeout_waits_for_a_node_that_comes_later(tmp_path):
    """`ros2 param get /cli_probe gain --timeout 30` issued before the node starts: it
    answers once the node is there (without --timeout: "Node not found" at once, as
    ros2cli's 1 s default)."""
    import subprocess
    sys.path.insert(0, str(DATA))
    from record_cli import start_graph, stop_graph
    env = ros_env(fresh_domain())
    ros2 = shutil.which("ros2", path=env["PATH"])
    early = subprocess.run([ros2, "param", "get", "/cli_probe", "gain"], env=env,
                           capture_output=True, text=True, timeout=60)
    assert early.returncode == 1 and "Node not found" in early.stderr, early
    waiting = subprocess.Popen([ros2, "param", "get", "/cli_probe", "gain", "--timeout", "30"],
                               env=env, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                               text=True)
    graph_proc = None
    try:
        time.sleep(2.0)
        assert waiting.poll() is None  # (still waiting for it)
        graph_proc = start_graph(env)
        out, err = waiting.communicate(timeout=60)
        assert waiting.returncode == 0 and out == "Double value is: 0.5\n", out + err
    finally:
        if waiting.poll() is None:
            waiting.kill()
            waiting.wait()
        if graph_proc is not None:
            stop_graph(graph_proc)
