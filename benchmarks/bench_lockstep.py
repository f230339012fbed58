"""Lock-step through ROS: bridge + controller + teacher as real processes over DDS
(loopback, own domain), started by
`ros2 launch gso_experiments scenario.launch.yaml scenario:=<name> mode:=lockstep`.
Real-time factor = simulated seconds per wall second, read from the bridge's
/diagnostics (published once per wall second) over a window after a warm-up.

Run: make bench   (or: source ros_ws/activate && python benchmarks/bench_lockstep.py)
Target (issue 14): >= 25x real time for spherical_distal (bridge + controller + sensor
teacher) on this machine, idle. Prints numbers only; nothing is asserted.
"""
import os
import signal
import subprocess
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.executors import SingleThreadedExecutor

from gso_msgs_py.dds import use_loopback_profile

WARM_UP, WINDOW = 4.0, 10.0  # wall seconds


def command(scenario: str, composed: bool) -> list[str]:
    if not composed:  # three processes, as the README's launch command
        return ["ros2", "launch", "gso_experiments", "scenario.launch.yaml",
                f"scenario:={scenario}", "mode:=lockstep"]
    from ament_index_python.packages import get_package_share_directory
    params = f"{get_package_share_directory('gso_experiments')}/params/{scenario}.yaml"
    return ["ros2", "run", "gso_experiments", "stack", "--ros-args", "--params-file", params,
            "-p", "mode:=lockstep"]


def measure(scenario: str, domain: int, composed: bool) -> float:
    env = dict(os.environ, ROS_DOMAIN_ID=str(domain), PYTHONUNBUFFERED="1")
    use_loopback_profile(env)
    launch = subprocess.Popen(command(scenario, composed), env=env, stdout=subprocess.DEVNULL,
                              stderr=subprocess.DEVNULL, start_new_session=True)
    os.environ["ROS_DOMAIN_ID"] = str(domain)
    use_loopback_profile()
    ctx = rclpy.Context()
    rclpy.init(context=ctx)
    node = rclpy.create_node("bench_lockstep", context=ctx)
    samples = []  # (wall, sim_time)

    def on_diag(msg):
        for st in msg.status:
            if st.name == "sim_bridge":
                values = {kv.key: kv.value for kv in st.values}
                samples.append((time.monotonic(), float(values["sim_time"])))
    node.create_subscription(DiagnosticArray, "/diagnostics", on_diag, 10)
    ex = SingleThreadedExecutor(context=ctx)
    ex.add_node(node)
    try:
        t0 = time.monotonic()
        while time.monotonic() - t0 < 60 and not any(s > 0 for _, s in samples):
            ex.spin_once(timeout_sec=0.1)  # until the stack runs
        start = time.monotonic()
        while time.monotonic() - start < WARM_UP + WINDOW:
            ex.spin_once(timeout_sec=0.1)
        window = [s for s in samples if s[0] >= start + WARM_UP]
        if len(window) < 2:
            return float("nan")
        (w0, s0), (w1, s1) = window[0], window[-1]
        return (s1 - s0) / (w1 - w0)
    finally:
        ex.shutdown()
        node.destroy_node()
        rclpy.shutdown(context=ctx)
        os.killpg(launch.pid, signal.SIGINT)
        try:
            launch.wait(timeout=20)
        except subprocess.TimeoutExpired:
            os.killpg(launch.pid, signal.SIGKILL)


if __name__ == "__main__":
    scenarios = sys.argv[1:] or ["spherical_distal", "twowheeled_cross_motor"]
    print(f"lock-step over ROS, real-time factor over {WINDOW:g} s after {WARM_UP:g} s warm-up"
          "; 3 processes: ros2 launch scenario.launch.yaml mode:=lockstep; 1 process: "
          "ros2 run gso_experiments stack")
    for i, name in enumerate(scenarios):
        for composed in (False, True):
            rtf = measure(name, 90 + 2 * i + composed, composed)
            print(f"  {name:26s} {'1 process ' if composed else '3 processes'}: {rtf:5.1f}x "
                  f"real time ({rtf * 100:6.0f} steps/s)"
                  + ("  (target >= 25x)" if name == "spherical_distal" else ""))
