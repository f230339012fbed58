"""Not collected by the suite: run by test_test_run.py as a nested pytest that starts
processes of every kind a test starts and then waits to be ended from outside."""
import os
import subprocess
import sys
import time
from pathlib import Path


def test_starts_processes_and_waits():
    from processes import VAR
    from rosproc import NodeProcess, fresh_domain
    out = Path(os.environ["GSO_STRAY_OUT"])
    domain = fresh_domain()
    node = NodeProcess(domain, out, "gso_controller", "homeokinetic", {"n_sensors": 2})
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain))
    subprocess.run(["ros2", "node", "list"], env=env, capture_output=True, timeout=60)
    subprocess.Popen([sys.executable, "-c", "import signal, time\n"
                      "signal.signal(signal.SIGTERM, signal.SIG_IGN)\ntime.sleep(600)"],
                     start_new_session=True)  # one that ignores SIGTERM
    (out / "token").write_text(os.environ[VAR])
    assert node.alive()
    time.sleep(600)
