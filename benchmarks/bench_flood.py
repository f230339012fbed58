"""The controller's loop rate and memory under a flood of garbage from another process.

A realtime controller (100 Hz on sim time) drives the SPHERICAL bridge; this
process floods `sensors` with NaN messages at a target rate, then sends 50
messages of 10^6 doubles on the reliable `teaching/reward`. Printed per phase:
achieved flood rate, the controller's loop rate (its /diagnostics), its RSS.
Targets (issue 10): >= 90 Hz at 2 000/s, >= 50 Hz at 10 000/s, memory back to
the baseline afterwards. Numbers only, nothing asserted (shared, noisy machine).

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_flood.py)
"""
from __future__ import annotations

import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from diagnostic_msgs.msg import DiagnosticArray  # noqa: E402
from rosproc import NodeProcess, Probe, fresh_domain  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

import gso_msgs_py as contract  # noqa: E402
from gso_msgs_py.dds import use_loopback_profile  # noqa: E402


def rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024
    return float("nan")


def controller_pid(proc: NodeProcess) -> int:
    """`ros2 run` execs the node, but the venv's .pth re-executes Python once: the
    node is the process itself or its only child."""
    children = Path(f"/proc/{proc.proc.pid}/task/{proc.proc.pid}/children").read_text().split()
    return int(children[0]) if children else proc.proc.pid


def main() -> None:
    use_loopback_profile()
    domain = fresh_domain()
    log_dir = Path(tempfile.mkdtemp(prefix="bench_flood_"))
    ctl = NodeProcess(domain, log_dir, "gso_controller", "homeokinetic",
                      {"n_sensors": 3, "use_sim_time": True})
    bridge = NodeProcess(domain, log_dir, "gso_sim_bridge", "sim_bridge", {"robot": "spherical"})
    probe = Probe(domain, "flooder")
    diags: list = []
    probe.node.create_subscription(DiagnosticArray, "/diagnostics", diags.append, 50)

    def loop_rate() -> float:
        for msg in reversed(diags):
            for st in msg.status:
                if st.name == "homeokinetic":
                    return float({kv.key: kv.value for kv in st.values}["loop_rate_hz"])
        return float("nan")

    try:
        if not probe.spin_until(lambda: loop_rate() > 50, 90):
            print("controller did not come up; log:", ctl.output())
            return
        probe.spin_for(3.0)
        pid = controller_pid(ctl)
        pub = probe.node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
        nan = contract.vector_msg([float("nan")] * 3, [], 0)
        print("phase                       flood msg/s   loop Hz   controller RSS MB")
        print(f"  baseline                  {0:>10}   {loop_rate():7.1f}   {rss_mb(pid):8.1f}")
        base_rss = rss_mb(pid)
        for target in (2_000, 10_000):
            sent, t0 = 0, time.monotonic()
            rates = []
            while time.monotonic() - t0 < 6.0:
                due = int((time.monotonic() - t0) * target)
                while sent < due:
                    pub.publish(nan)
                    sent += 1
                probe.executor.spin_once(timeout_sec=0)
                if time.monotonic() - t0 > 3.0 and diags:
                    rates.append(loop_rate())
            achieved = sent / (time.monotonic() - t0)
            print(f"  NaN sensors at {target:>6}/s  {achieved:>10.0f}   "
                  f"{np.median(rates) if rates else float('nan'):7.1f}   {rss_mb(pid):8.1f}")
            probe.spin_for(2.0)
        big = probe.node.create_publisher(JointState, contract.REWARD, contract.TEACHING_QOS)
        msg = contract.vector_msg(np.zeros(1_000_000), [], 0)
        t0 = time.monotonic()
        rates = []
        for _ in range(50):
            big.publish(msg)
            probe.executor.spin_once(timeout_sec=0.02)
            rates.append(loop_rate())
        print(f"  50 x 10^6 doubles reward  {50 / (time.monotonic() - t0):>10.0f}   "
              f"{min(rates):7.1f}   {rss_mb(pid):8.1f}  (lowest loop rate while sending)")
        probe.spin_for(10.0)
        print(f"  10 s after                {0:>10}   {loop_rate():7.1f}   {rss_mb(pid):8.1f}"
              f"  (baseline {base_rss:.1f} MB)")
    finally:
        probe.close()
        bridge.stop()
        ctl.stop()


if __name__ == "__main__":
    main()
