"""Record what the upstream `ros2 launch` (launch/launch_ros, Jazzy) does with the cases of
node_cases.yaml (what a node gets: argv, name, namespace, typed parameters, remaps) and
output_cases.yaml (the lines its processes and the launcher print, on the screen and in the
launch log file); writes node_cases.json and output_cases.json beside them, which
tests/test_launch_fallback.py compares our fallback against. A file upstream refuses is
recorded as null.

Run with the upstream ros2 first on PATH (see README.md here), e.g.
    PATH=/path/to/upstream/bin:$PATH python tests/data/launch/record_launch.py
The node is report_node.py: it prints one REPORT line and ends.
"""
from __future__ import annotations

import json
import os
import re
import shutil
import signal
import subprocess
import sys
import tempfile
from pathlib import Path

import yaml

HERE = Path(__file__).parent
RECORDED_WITH = ("launch 3.4.3, launch_ros 0.26.6 (ros2/launch, ros2/launch_ros jazzy "
                 "branches)")


def launch(ros2: str, case: dict, env: dict | None = None) -> subprocess.CompletedProcess:
    """Run a case (its `launch` text: YAML; its `xml` text: XML) with `ros2 launch` and the
    case's `args` after the file, its `env` added, sent SIGINT `interrupt` seconds after
    the start if the case says so; the lines of its launch
    log file (ROS_LOG_DIR is a folder of its own) are `.log_text`."""
    with tempfile.TemporaryDirectory() as tmp:
        kind = "xml" if "xml" in case else "yaml"
        path = Path(tmp) / f"case.launch.{kind}"
        path.write_text(case.get("launch", case.get("xml")).replace(
            "REPORT", str(HERE / "report_node.py")).replace(
            "PARAMS_FILE", str(HERE / "allow_substs.params.yaml")))
        logs = Path(tmp) / "log"
        proc = subprocess.Popen([ros2, "launch", str(path), *case.get("args", [])],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                preexec_fn=_default_sigint,
                                env={**(env or os.environ), **case.get("env", {}),
                                     "ROS_LOG_DIR": str(logs)})
        try:
            if "interrupt" in case:  # Ctrl-C that many seconds after the start
                try:
                    proc.wait(timeout=case["interrupt"])
                except subprocess.TimeoutExpired:
                    proc.send_signal(signal.SIGINT)
            out, err = proc.communicate(timeout=60)
        finally:
            if proc.poll() is None:
                proc.kill()
                proc.wait()
        res = subprocess.CompletedProcess(proc.args, proc.returncode, out, err)
        res.log_text = "".join(f.read_text() for f in sorted(logs.glob("*/launch.log"))
                               if not f.parent.is_symlink())  # (launch's "latest" link)
        return res


def _default_sigint() -> None:
    """(A background job of a non-interactive shell starts with SIGINT ignored; a launcher
    that inherits that cannot be interrupted.)"""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def report(res: subprocess.CompletedProcess) -> dict | None:
    for line in res.stdout.splitlines():
        if "REPORT " in line:
            return json.loads(line[line.index("REPORT ") + 7:])
    return None


def output_lines(res: subprocess.CompletedProcess) -> list[str] | None:
    """The process lines, sorted (processes interleave), pids as N; the launcher's own
    [launch] lines are left out. None: the file was refused (nothing started)."""
    lines = res.stdout.splitlines() + res.stderr.splitlines()
    kept = sorted(re.sub(r"pid \[?\d+", "pid N", x).replace(str(HERE / "report_node.py"),
                                                               "REPORT")
                  for x in lines if x.startswith("[") and "[launch]" not in x)
    return kept or None


def log_lines(res: subprocess.CompletedProcess) -> list[str]:
    """The process lines of the launch log file, sorted, pids as N: each must begin with the
    time it was written (seconds, 7 decimals), which is taken off; a line without it is
    kept whole, after "NO TIME: " (of a traceback only its last line). The "All log files"
    line (it names the folder) is left out."""
    out, traceback = [], False
    for line in res.log_text.splitlines():
        m = re.match(r"\d{10}\.\d{7} (.*)$", line)
        if not m and (not line.strip() or line == "Traceback (most recent call last):"
                      or (traceback and line[0].isspace())):
            traceback = traceback or line.startswith("Traceback")
            continue  # a traceback's frames (of the upstream's own code): its last line stays
        traceback = False
        text = m.group(1) if m else f"NO TIME: {line}"
        if "All log files can be found below" not in text:
            out.append(re.sub(r"pid \[?\d+", "pid N", text).replace(
                str(HERE / "report_node.py"), "REPORT"))
    return sorted(out)


def outputs(res: subprocess.CompletedProcess) -> dict:
    """What an output case records: the screen's process lines and the log's lines."""
    return {"screen": output_lines(res), "log": log_lines(res)}


def main() -> None:
    ros2 = shutil.which("ros2")
    print(f"recording with {ros2}", file=sys.stderr)
    for name, what in (("node_cases", report), ("output_cases", outputs)):
        out = []
        for case in yaml.safe_load((HERE / f"{name}.yaml").read_text()):
            got = what(launch(ros2, case))
            out.append({"case": case["case"], "got": got})
            print(f"{case['case']}: {got}", file=sys.stderr)
        (HERE / f"{name}.json").write_text(json.dumps(
            {"recorded_with": RECORDED_WITH, "cases": out}, indent=1) + "\n")


if __name__ == "__main__":
    main()
