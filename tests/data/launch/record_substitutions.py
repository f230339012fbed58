"""Record how the upstream `ros2 launch` (launch/launch_ros, Jazzy) reads each case of
substitution_cases.txt; writes substitutions.json beside it, which
tests/test_launch_fallback.py compares our fallback against.

Run it with the upstream ros2 first on PATH (a checkout of ros2/launch, launch_ros and
ros2cli installed into a venv beside our rclpy wheels), e.g.
    PATH=/path/to/upstream-venv/bin:$PATH python tests/data/launch/record_substitutions.py
Each case is the text of an `executable`'s cmd after a fixed prefix: the process prints
the argv launch gave it, or launch refuses the file (recorded as null).
"""
from __future__ import annotations

import ast
import json
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

HERE = Path(__file__).parent
PRINT_ARGV = 'python3 -c "import sys; print(sys.argv[1:])" CASE '
CONFIGS = {"gamma": "0.05", "empty": "", "a_b": "ab", "spaced": "p q"}


def launch_file(case: str) -> str:
    lines = ["launch:"] + [f"- arg: {{name: {k}, default: {json.dumps(v)}}}"
                           for k, v in CONFIGS.items()]
    lines.append(f"- executable: {{cmd: {json.dumps(PRINT_ARGV + case)}, output: screen}}")
    return "\n".join(lines) + "\n"


def cases() -> list[str]:
    return [c for c in (HERE / "substitution_cases.txt").read_text().splitlines()
            if c and not c.startswith("#")]


def main() -> None:
    ros2 = shutil.which("ros2")
    print(f"recording with {ros2}", file=sys.stderr)
    env = dict(os.environ, HOME=os.environ.get("HOME", "/root"))
    out = []
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "case.launch.yaml"
        for case in cases():
            path.write_text(launch_file(case))
            res = subprocess.run([ros2, "launch", str(path)], env=env, capture_output=True,
                                 text=True, timeout=60)
            argv = None
            for line in res.stdout.splitlines() + res.stderr.splitlines():
                if "['CASE'" in line:
                    argv = [a.replace(tmp, "<dir>") for a in
                            ast.literal_eval(line[line.index("['CASE'"):])[1:]]
            out.append({"case": case, "argv": argv})
            print(f"{case!r} -> {argv}", file=sys.stderr)
    (HERE / "substitutions.json").write_text(json.dumps(
        {"recorded_with": "launch 3.4.3, launch_ros 0.26.6 (ros2/launch, ros2/launch_ros "
                          "jazzy branches)", "configs": CONFIGS, "cases": out}, indent=1) + "\n")


if __name__ == "__main__":
    main()
