"""Record the upstream ros2cli's output (stdout, exit code) for each case of
cli_cases.yaml into cli_cases.json; tests/test_cli_upstream.py compares ours against it.
Cases with `graph: true` run while graph_node.py (a fixed publisher and service) runs.

Run with the upstream ros2 first on PATH (see tests/data/launch/README.md for how it was
installed), after `source ros_ws/activate`:
    PATH=/path/to/upstream/bin:$PATH python tests/data/cli/record_cli.py
"""
from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import yaml

HERE = Path(__file__).parent


def start_graph(env: dict) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, str(HERE / "graph_node.py")], env=env,
                            start_new_session=True)


def stop_graph(graph: subprocess.Popen) -> None:
    os.killpg(graph.pid, signal.SIGINT)
    try:
        graph.wait(10)
    except subprocess.TimeoutExpired:
        os.killpg(graph.pid, signal.SIGKILL)
        graph.wait()


WAITING = "waiting for service to become available...\n"


REPO = str(HERE.parents[2])


def _plain(text: str) -> str:
    """This checkout's path as REPO; the program name ros2cli got when run as `python -c`
    (its `-c run` in usage lines) as `ros2`."""
    return text.replace(REPO, "REPO").replace("usage: -c ", "usage: ros2 ").replace(
        "\n-c ", "\nros2 ")


def run(ros2: str, case: dict, env: dict) -> dict:
    """stdout (less the line a service call prints while discovery is not done yet: it
    depends on timing), the exit code, and stderr where the case says `stderr: true`."""
    res = subprocess.run([ros2, *case["args"]], env=env, capture_output=True, text=True,
                         timeout=60, input=case.get("stdin", ""))
    got = {"stdout": _plain(res.stdout.replace(WAITING, "")), "rc": res.returncode}
    if case.get("stderr"):
        got["stderr"] = _plain(res.stderr)
    return got


def main() -> None:
    ros2 = shutil.which("ros2")
    print(f"recording with {ros2}", file=sys.stderr)
    env = dict(os.environ, ROS_DOMAIN_ID=os.environ.get("ROS_DOMAIN_ID", "77"))
    cases = yaml.safe_load((HERE / "cli_cases.yaml").read_text())
    graph = start_graph(env)
    time.sleep(3)
    out = []
    try:
        for case in cases:
            got = run(ros2, case, env)
            out.append({"args": case["args"], **got})
            print(case["args"], got["rc"], got["stdout"][:60].replace("\n", "|"),
                  file=sys.stderr)
    finally:
        stop_graph(graph)
    (HERE / "cli_cases.json").write_text(json.dumps(
        {"recorded_with": "ros2cli 0.32.2, rosidl_runtime_py 0.13.1 (ros2/ros2cli, "
                          "ros2/rosidl_runtime_py jazzy branches)", "cases": out},
         indent=1) + "\n")


if __name__ == "__main__":
    main()
