"""`make demo`: the default scenario through the real node stack.

SPHERICAL with distal teaching x_G = (0, x2, x3), in lock-step (faster than
real time): `ros2 launch` starts the bridge, the controller and the sensor
teacher; `ros2 bag record` writes an MCAP bag; the first half runs with
gamma = 0, then gamma is raised at run time with `ros2 param set`, exactly as
a user would. At the end: a summary (share of rotation about each internal
axis before / after, errors), a PNG figure and an MP4 of the robot (rendered
from the recorded odometry and motor commands).

    python -m gso_experiments.demo [--minutes 6] [--gamma 0.01] [--out out/demo]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from gso_msgs_py.stops import dies_with_me


def _ros2(args: list[str], env: dict, **kw) -> subprocess.Popen:
    """A `ros2` command of the demo: in a session of its own (the terminal's Ctrl-C is the
    demo's to hand on), and stopped (SIGTERM) if the demo dies without stopping it."""
    return subprocess.Popen(["ros2", *args], env=env, start_new_session=True,
                            preexec_fn=dies_with_me(), **kw)


def _stop(proc: subprocess.Popen, timeout: float = 20.0) -> None:
    if proc.poll() is None:
        os.killpg(proc.pid, signal.SIGINT)
        try:
            proc.wait(timeout)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait(5)


SCENARIO = "spherical_distal"


class Monitor:
    """The demo's view of the run - odometry, motor commands, errors - taken from its
    subscriptions with `contract.drain` (an executor falls behind at ~1 kHz); reliable
    and deep, so the summary sees every step."""

    def __init__(self, node):
        from nav_msgs.msg import Odometry

        import gso_msgs_py
        self.contract = gso_msgs_py
        from rclpy.qos import QoSProfile, ReliabilityPolicy
        from sensor_msgs.msg import JointState
        self.rec = {"t": [], "w_body": [], "pos": [], "quat": [], "y": {}, "err": []}
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.node = node
        self.handlers = {node.create_subscription(cls, topic, fn, qos): fn for cls, topic, fn in (
            (Odometry, "odom", self._odom), (JointState, "motors", self._motors),
            (JointState, "/homeokinetic/errors", self._errors))}

    def _odom(self, msg) -> None:
        self.rec["t"].append(self.contract.stamp_ns(msg.header.stamp) / 1e9)
        tw, pp, q = msg.twist.twist.angular, msg.pose.pose.position, msg.pose.pose.orientation
        self.rec["w_body"].append((tw.x, tw.y, tw.z))
        self.rec["pos"].append((pp.x, pp.y, pp.z))
        self.rec["quat"].append((q.w, q.x, q.y, q.z))

    def _motors(self, msg) -> None:
        self.rec["y"][self.contract.stamp_ns(msg.header.stamp)] = tuple(msg.position)

    def _errors(self, msg) -> None:
        self.rec["err"].append((self.contract.stamp_ns(msg.header.stamp) / 1e9, *msg.position))

    def drain(self) -> int:
        return self.contract.drain(self.handlers, lambda sub, msg: self.handlers[sub](msg))

    @property
    def now(self) -> float:
        """Sim time of the newest odometry, s."""
        return self.rec["t"][-1] if self.rec["t"] else 0.0

    def connected(self) -> bool:
        """Bridge and controller publishing, this monitor and the recorder listening."""
        return (self.node.count_publishers("odom") >= 1
                and self.node.count_subscribers("odom") >= 2
                and self.node.count_publishers("/homeokinetic/errors") >= 1)


class ParamChanges:
    """`ros2 param set /homeokinetic ...` run beside the loop, which keeps draining."""

    def __init__(self, env: dict):
        self.env, self.pending, self.gamma_changed_at = env, [], None

    def set(self, name: str, value: str) -> None:
        cmd = ["ros2", "param", "set", "/homeokinetic", name, value]
        self.pending.append((" ".join(cmd), name, subprocess.Popen(
            cmd, env=self.env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True,
            preexec_fn=dies_with_me())))

    def report(self, now: float, write) -> None:
        for item in list(self.pending):
            cmd, name, proc = item
            if proc.poll() is not None:
                write(f"  {cmd}: {proc.stdout.read().strip()} (at t = {now:.1f} s)")
                if name == "gamma":
                    self.gamma_changed_at = now  # the split is at the change, not the request
                self.pending.remove(item)

    def settled(self, write) -> bool:
        """Every change asked for is done (each said with `write`)."""
        self.report(0.0, write)
        return not self.pending


class Pause:
    """The bridge's `~/pause` service, called from a node of the demo's own: the
    simulation stands still while `ros2 param set` runs (a command that takes ~1 s, and
    more on a loaded machine, while the lock-step run goes twice as fast as real time: the
    switch would drift by many simulated seconds)."""

    def __init__(self, ctx):
        import rclpy
        from rclpy.executors import SingleThreadedExecutor
        from std_srvs.srv import SetBool
        self.request = SetBool.Request
        self.node = rclpy.create_node("_gso_demo_pause", context=ctx,
                                      start_parameter_services=False)
        self.client = self.node.create_client(SetBool, "/sim_bridge/pause")
        self.executor = SingleThreadedExecutor(context=ctx)
        self.executor.add_node(self.node)
        self.paused = False

    def set(self, paused: bool, timeout: float = 30.0) -> None:
        if not self.client.wait_for_service(timeout_sec=timeout):
            raise RuntimeError("no /sim_bridge/pause service")
        future = self.client.call_async(self.request(data=paused))
        self.executor.spin_until_future_complete(future, timeout_sec=timeout)
        if not future.done():
            raise RuntimeError(f"/sim_bridge/pause did not answer within {timeout:g} s")
        self.paused = paused

    def close(self) -> None:
        self.executor.shutdown(timeout_sec=1.0)
        self.node.destroy_node()


def main(argv=None) -> int:
    p = argparse.ArgumentParser(prog="demo", description=__doc__.split("\n\n")[0])
    p.add_argument("--minutes", type=float, default=6.0, help="simulated minutes in all")
    p.add_argument("--gamma", type=float, default=0.01, help="gamma of the second half")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", type=Path, default=Path("out/demo"))
    p.add_argument("--video-seconds", type=float, default=20.0)
    p.add_argument("--domain", type=int, default=None,
                   help="ROS_DOMAIN_ID of the demo's stack (default: one from the process id)")
    a = p.parse_args(argv)
    if a.domain is not None and not 0 <= a.domain <= 232:
        p.error(f"--domain must be a ROS domain id 0..232, got {a.domain}")
    from gso_msgs_py.stops import on_stop, raise_interrupt
    on_stop(raise_interrupt)  # Ctrl-C, SIGTERM, a closed terminal: the stack is stopped
    try:
        return _demo(a, p)
    except KeyboardInterrupt:
        print("\ndemo: stopped; the stack and the recording were ended", file=sys.stderr)
        return 130


def _demo(a, p) -> int:
    from .scenario import check_overrides, load_scenario
    try:
        check_overrides(gamma=a.gamma, minutes=a.minutes, seed=a.seed)
    except ValueError as exc:
        p.error(str(exc))
    from gso_sim_bridge.robots import BRIDGE_DEFAULTS
    period = float({**BRIDGE_DEFAULTS, **load_scenario(SCENARIO).bridge}["control_period"])
    import rclpy
    from tqdm import tqdm

    from gso_msgs_py.dds import use_loopback_profile

    out = a.out
    out.mkdir(parents=True, exist_ok=True)
    bag_dir = out / "bag"
    if bag_dir.exists():
        import shutil
        shutil.rmtree(bag_dir)
    domain = a.domain if a.domain is not None else 1 + (os.getpid() % 100)
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain), "PYTHONUNBUFFERED": "1"}
    use_loopback_profile(env)
    use_loopback_profile()
    total, switch = 60.0 * a.minutes, 30.0 * a.minutes
    print(f"demo: SPHERICAL, distal teaching, lock-step, {a.minutes:g} simulated min "
          f"(gamma 0, then {a.gamma:g} from {switch:g} s); ROS_DOMAIN_ID={domain}")
    ctx = rclpy.Context()
    rclpy.init(context=ctx, domain_id=domain)
    node = rclpy.create_node("_gso_demo", context=ctx, start_parameter_services=False)
    monitor, params, pause = Monitor(node), ParamChanges(env), Pause(ctx)
    log = open(out / "launch.log", "w")  # noqa: SIM115 - closed in finally
    wall0 = time.monotonic()
    launch = _ros2(["launch", "gso_experiments", "scenario.launch.yaml", f"scenario:={SCENARIO}",
                    "mode:=lockstep", "gamma:=0.0", f"seed:={a.seed}", f"duration:={total}",
                    "start_paused:=true"],
                   env, stdout=log, stderr=subprocess.STDOUT)
    bag = None
    try:
        bag = _ros2(["bag", "record", "-o", str(bag_dir), "/sensors", "/motors", "/odom",
                     "/teaching/sensor_target", "/homeokinetic/errors"], env,
                    stdout=log, stderr=subprocess.STDOUT)
        _wait(lambda: monitor.connected(), launch, 120, out)  # no step unseen
        params.set("guidance_start", "0.0")  # (before the start: in force at the switch)
        _wait(lambda: params.settled(print), launch, 60, out)
        time.sleep(0.5)
        print("ros2 service call /sim_bridge/pause std_srvs/srv/SetBool '{data: false}'")
        subprocess.run(["ros2", "service", "call", "/sim_bridge/pause", "std_srvs/srv/SetBool",
                        "{data: false}"], env=env, capture_output=True, timeout=60, check=True,
                       preexec_fn=dies_with_me())  # (it would wait for the service for ever)
        bar = tqdm(total=round(total), unit="sim s", desc="simulating",
                   mininterval=0.5 if sys.stderr.isatty() else 5.0)
        _simulate(monitor, params, pause, launch, bar, a.gamma, switch, total, period, out)
        bar.close()
    finally:
        if bag is not None:
            _stop(bag)
        _stop(launch)
        log.close()
        pause.close()
        node.destroy_node()
        rclpy.try_shutdown(context=ctx)
    wall = time.monotonic() - wall0
    rec, split = monitor.rec, params.gamma_changed_at or switch
    summary = summarize(rec, split, a.gamma, total, wall, period)
    (out / "summary.json").write_text(json.dumps(summary, indent=1))
    figure = plot(rec, split, out / "demo.png")
    video = render_video(rec, out / "robot.mp4", a.video_seconds, split)
    print_summary(summary)
    print(f"outputs:\n  bag     {bag_dir} (MCAP; `ros2 bag info {bag_dir}`)\n"
          f"  summary {out / 'summary.json'}\n  figure  {figure}\n  video   {video}\n"
          f"  log     {out / 'launch.log'}")
    return 0


def _wait(condition, launch, timeout: float, out: Path) -> None:
    end = time.monotonic() + timeout
    while not condition():
        if time.monotonic() > end or launch.poll() is not None:
            raise RuntimeError(f"the stack did not come up; see {out / 'launch.log'}")
        time.sleep(0.1)


def _simulate(monitor: Monitor, params: ParamChanges, pause: Pause, launch, bar,
              gamma: float, switch: float, total: float, period: float, out: Path) -> None:
    """Drain until the end of the run; guidance on at once (the scenario file delays it to
    600 s, the paper's protocol; the demo switches it with gamma alone), gamma raised at
    `switch`, the simulation paused until the command has done it. Fails after 60 s wall
    without progress."""
    raised = False
    last_t, last_progress = None, time.monotonic()
    while True:
        if not monitor.drain():
            time.sleep(0.002)
        now = monitor.now
        bar.update(max(0, round(now) - bar.n))
        if launch.poll() is not None:
            raise RuntimeError(f"the launch ended early; see {out / 'launch.log'}")
        if not raised and now >= switch:
            pause.set(True)
            bar.write(f"t = {now:.1f} s: ros2 param set /homeokinetic gamma {gamma:g} "
                      "(the simulation paused meanwhile)")
            params.set("gamma", f"{gamma}")
            raised = True
        params.report(now, bar.write)
        if pause.paused and not params.pending:
            pause.set(False)
        if now >= total - 1.1 * period and not params.pending:
            return
        if now != last_t:
            last_t, last_progress = now, time.monotonic()
        elif time.monotonic() - last_progress > 60:
            raise RuntimeError("no progress for 60 s")


def summarize(rec, switch, gamma, total, wall, period: float) -> dict:
    from . import metrics
    t = np.array(rec["t"])
    w = np.array(rec["w_body"])
    dt = float(np.median(np.diff(t))) if len(t) > 1 else period
    axes = metrics.major_axis(w, dt)
    before, after = axes[t < switch], axes[t >= switch]
    err = np.array(rec["err"]) if rec["err"] else np.zeros((0, 5))
    eb, ea = err[err[:, 0] < switch], err[err[:, 0] >= switch]
    return {"simulated_s": float(t[-1]) if len(t) else 0.0, "wall_s": wall,
            "real_time_factor": float(t[-1] / wall) if len(t) else 0.0,
            "gamma_after": gamma, "switch_s": switch,
            "before": {**metrics.axis_shares(before),
                       "prediction_error": float(eb[:, 1].mean()) if len(eb) else None,
                       "postdiction_error": float(eb[:, 2].mean()) if len(eb) else None},
            "after": {**metrics.axis_shares(after),
                      "prediction_error": float(ea[:, 1].mean()) if len(ea) else None,
                      "postdiction_error": float(ea[:, 2].mean()) if len(ea) else None,
                      "teaching_error": float(ea[ea[:, 4] > 0, 3].mean())
                      if len(ea) and (ea[:, 4] > 0).any() else None},
            "odometry_messages": len(t), **_missing(t, total, period)}


def _missing(t: np.ndarray, total: float, period: float) -> dict:
    """Which control steps the demo's monitor did not receive (should be none)."""
    got = np.unique(np.round(t / period).astype(np.int64))
    missing = np.setdiff1d(np.arange(int(round(total / period))), got)
    runs = np.split(missing, np.where(np.diff(missing) != 1)[0] + 1) if len(missing) else []
    return {"missing_steps": int(len(missing)),
            "missing_runs": [[float(r[0] * period), len(r)] for r in runs[:10]]}


def print_summary(s: dict) -> None:
    print(f"\n{s['simulated_s']:.0f} simulated s in {s['wall_s']:.0f} s wall "
          f"({s['real_time_factor']:.1f}x real time)")
    for part, label in (("before", "gamma = 0"), ("after", f"gamma = {s['gamma_after']:g}")):
        d = s[part]
        shares = ", ".join(f"axis {i + 1}: {100 * v:.0f} %" for i, v in
                           enumerate(d["share_per_axis"]))
        extra = f", E_G {d['teaching_error']:.3g}" if d.get("teaching_error") else ""
        print(f"  {label:12s} rotation {shares} (rolling {100 * d['rotating_fraction']:.0f} % "
              f"of the time, {d['axis_changes']} changes); prediction error "
              f"{d['prediction_error']:.3g}, postdiction error {d['postdiction_error']:.3g}"
              f"{extra}")


def plot(rec, switch, path: Path) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import metrics
    from .figures import save_figure
    t = np.array(rec["t"])
    w = np.array(rec["w_body"])
    fig, ax = plt.subplots(2, 1, figsize=(10, 6), sharex=True)
    smooth = metrics.smoothed(np.abs(w), 0.01, metrics.MAJOR_AXIS_TAU)
    for i, c in enumerate(("tab:red", "tab:green", "tab:blue")):
        ax[0].plot(t, smooth[:, i], color=c, lw=0.8, label=f"|ω| about axis {i + 1}")
    ax[0].set_ylabel("rad/s (smoothed)")
    ax[0].legend(loc="upper left")
    if rec["err"]:
        e = np.array(rec["err"])
        ax[1].semilogy(e[:, 0], metrics.smoothed(e[:, 2:3], 0.01, 1.0), lw=0.8,
                       label="postdiction error |v|²")
        ax[1].semilogy(e[:, 0], metrics.smoothed(e[:, 1:2], 0.01, 1.0), lw=0.8,
                       label="prediction error |ξ|²")
        ax[1].legend(loc="upper left")
    for a_ in ax:
        a_.axvline(switch, color="k", ls="--", lw=1)
    ax[1].set_xlabel("simulated time, s (dashed: gamma raised)")
    fig.suptitle("SPHERICAL, distal teaching toward rolling about axis 1")
    fig.tight_layout()
    save_figure(fig, path)
    return path


def render_video(rec, path: Path, seconds: float, switch: float) -> Path | None:
    """Replay the recorded poses (odometry) and mass positions (motor commands)."""
    try:
        import mujoco

        from gso_sim_bridge.registry import make_robot
        from gso_sim_bridge.render import VideoRecorder
    except ImportError:
        return None
    robot = make_robot("spherical")
    t = np.array(rec["t"])
    start = np.searchsorted(t, max(switch, t[-1] - seconds)) if len(t) else 0
    vid = VideoRecorder(robot, path, fps=25, every=4, width=480, height=360)
    sliders = [robot.model.joint(f"slider{i}").qposadr[0] for i in (1, 2, 3)]
    for k in range(start, len(t)):
        robot.data.qpos[0:3] = rec["pos"][k]
        robot.data.qpos[3:7] = rec["quat"][k]
        y = rec["y"].get(round(t[k] * 1e9))
        if y is not None:
            # (the servo's target: LpzRobots' slider puts the mass at -y * range)
            robot.data.qpos[sliders] = -np.asarray(y) * robot.config.pendular_range
        mujoco.mj_forward(robot.model, robot.data)
        vid.capture()
    return vid.close() if vid.frames else None


if __name__ == "__main__":
    sys.exit(main())
