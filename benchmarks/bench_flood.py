"""The controller's loop rate and memory under a flood of garbage from another process.

A realtime controller (100 Hz on sim time) drives the SPHERICAL bridge; this
process floods `sensors` with NaN messages at a target rate, then sends three
bursts of 50 messages of 10^6 doubles on the reliable `teaching/reward`. Printed per phase:
achieved flood rate, the controller's loop rate (its /diagnostics), its RSS.
Targets (issue 10): >= 90 Hz at 2 000/s, >= 50 Hz at 10 000/s, memory back to
the baseline afterwards. Numbers only, nothing asserted (shared, noisy machine).

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_flood.py)
"""
from __future__ import annotations

import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
from diagnostic_msgs.msg import DiagnosticArray
from rosgraph_msgs.msg import Clock  # noqa: E402
from rosproc import NodeProcess, Probe, fresh_domain, ros_env  # noqa: E402
from sensor_msgs.msg import JointState  # noqa: E402

import gso_msgs_py as contract  # noqa: E402
from gso_msgs_py.dds import use_loopback_profile  # noqa: E402

FLOOD_RATES = (2_000, 10_000)
BURSTS = 3  # of 50 big reward messages each, 10 s apart
FLOODER = """
import sys, time
import rclpy
from gso_msgs_py.dds import use_loopback_profile
import gso_msgs_py as contract
from sensor_msgs.msg import JointState
use_loopback_profile()
rate, seconds = float(sys.argv[1]), float(sys.argv[2])
rclpy.init()
node = rclpy.create_node("flooder")
pub = node.create_publisher(JointState, "sensors", contract.stream_qos("realtime"))
time.sleep(1.0)  # discovery
msg = contract.vector_msg([float("nan")] * 3, [], 0)
sent, t0 = 0, time.monotonic()
while time.monotonic() - t0 < seconds:
    due = int((time.monotonic() - t0) * rate)
    while sent < due:
        pub.publish(msg)
        sent += 1
    time.sleep(0.0005)
print(sent / (time.monotonic() - t0))
"""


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
    steps: list = []
    probe.node.create_subscription(DiagnosticArray, "/diagnostics", lambda m: on_diag(m), 50)
    clock: list = []
    probe.node.create_subscription(Clock, "/clock", lambda m: clock.append(
        (time.monotonic(), contract.stamp_ns(m.clock) / 1e9)), 10)

    def sim_rate(since: float) -> float:
        """Simulated seconds per wall second from /clock since `since` (monotonic)."""
        pts = [p for p in clock if p[0] >= since]
        return (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0]) if len(pts) > 2 else 0.0

    def diag(key: str) -> float:
        for msg in reversed(diags):
            for st in msg.status:
                if st.name == "homeokinetic":
                    return float({kv.key: kv.value for kv in st.values}[key])
        return float("nan")

    def loop_rate() -> float:
        return diag("loop_rate_hz")

    def steps_per_s(since: float) -> float:
        """Controller steps per wall second from its `steps` counter since `since`."""
        pts = [p for p in steps if p[0] >= since]
        return (pts[-1][1] - pts[0][1]) / (pts[-1][0] - pts[0][0]) if len(pts) > 1 else 0.0

    def on_diag(msg):
        diags.append(msg)
        for st in msg.status:
            if st.name == "homeokinetic":
                steps.append((time.monotonic(),
                              int({kv.key: kv.value for kv in st.values}["steps"])))

    try:
        if not probe.spin_until(lambda: loop_rate() > 50, 90):
            print("controller did not come up; log:", ctl.output())
            return
        probe.spin_for(3.0)
        pid = controller_pid(ctl)
        print("phase                       flood msg/s   loop Hz   controller RSS MB")
        print(f"  baseline                  {0:>10}   {loop_rate():7.1f}   {rss_mb(pid):8.1f}")
        base_rss = rss_mb(pid)
        for target in FLOOD_RATES:  # the flood comes from its own process
            t0 = time.monotonic()
            flood = subprocess.Popen([sys.executable, "-c", FLOODER, str(target), "6.0"],
                                     env=ros_env(domain), stdout=subprocess.PIPE, text=True)
            probe.spin_until(lambda f=flood: f.poll() is not None, 60)  # observing meanwhile
            out = flood.communicate()[0].split()
            achieved = float(out[-1]) if out else 0.0
            print(f"  NaN sensors at {target:>6}/s  {achieved:>10.0f}   "
                  f"{steps_per_s(t0 + 2.0):7.1f}   {rss_mb(pid):8.1f}"
                  f"  (sim/wall {sim_rate(t0 + 2.0):.2f}; ticks without a new reading so far: "
                  f"{diag('ticks_without_reading'):.0f})")
            probe.spin_for(2.0)
        big = probe.node.create_publisher(JointState, contract.REWARD, contract.TEACHING_QOS)
        msg = contract.vector_msg(np.zeros(1_000_000), [], 0)
        for burst in range(1, BURSTS + 1):
            t0 = time.monotonic()
            rates = []
            for _ in range(50):
                big.publish(msg)
                probe.executor.spin_once(timeout_sec=0.02)
                rates.append(loop_rate())
            print(f"  burst {burst}: 50 x 10^6 doubles {50 / (time.monotonic() - t0):>6.0f}   "
                  f"{min(rates):7.1f}   {rss_mb(pid):8.1f}  (lowest loop rate while sending)")
            probe.spin_for(10.0)
            print(f"    10 s after burst {burst}       {0:>6}   {loop_rate():7.1f}   "
                  f"{rss_mb(pid):8.1f}  (baseline {base_rss:.1f} MB)")
        probe.spin_for(20.0)
        print(f"  30 s after the last        {0:>6}   {loop_rate():7.1f}   "
              f"{rss_mb(pid):8.1f}  (baseline {base_rss:.1f} MB)")
    finally:
        probe.close()
        bridge.stop()
        ctl.stop()


if __name__ == "__main__":
    main()
