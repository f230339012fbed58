"""Record what a node gets from the upstream `ros2 launch` (launch/launch_ros, Jazzy) for
each case of node_cases.yaml; writes node_cases.json beside it, which
tests/test_launch_fallback.py compares our fallback against.

Run with the upstream ros2 first on PATH (see README.md here), e.g.
    PATH=/path/to/upstream/bin:$PATH python tests/data/launch/record_nodes.py
The node is report_node.py: it prints one REPORT line (argv, name, namespace, typed
parameters, where `chatter` resolves to) and ends; a refused file is recorded as null.
"""
from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

HERE = Path(__file__).parent


def run_case(ros2: str, text: str) -> dict | None:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.launch.yaml"
        path.write_text(text.replace("REPORT", str(HERE / "report_node.py")))
        res = subprocess.run([ros2, "launch", str(path)], capture_output=True, text=True,
                             timeout=60, env=dict(os.environ))
    for line in res.stdout.splitlines():
        if "REPORT " in line:
            return json.loads(line[line.index("REPORT ") + 7:])
    return None


def main() -> None:
    ros2 = shutil.which("ros2")
    print(f"recording with {ros2}", file=sys.stderr)
    out = []
    for case in yaml.safe_load((HERE / "node_cases.yaml").read_text()):
        got = run_case(ros2, case["launch"])
        out.append({"case": case["case"], "got": got})
        print(f"{case['case']}: {got}", file=sys.stderr)
    (HERE / "node_cases.json").write_text(json.dumps(
        {"recorded_with": "launch 3.4.3, launch_ros 0.26.6 (ros2/launch, ros2/launch_ros "
                          "jazzy branches)", "cases": out}, indent=1) + "\n")


if __name__ == "__main__":
    main()
