"""The ros2 command line against one small graph, started once for the module (the
checks only read it or touch what they own): a paused bridge and two controllers of one
name. Each expectation is what Jazzy's ros2cli answers on the same graph."""
from __future__ import annotations

import subprocess

import pytest
from rosproc import NodeProcess, Probe, fresh_domain, ros_env

pytestmark = pytest.mark.xdist_group("cli_graph")  # one worker starts the graph, once


@pytest.fixture(scope="module")
def graph(tmp_path_factory):
    domain = fresh_domain()
    tmp = tmp_path_factory.mktemp("graph")
    procs = [NodeProcess(domain, tmp, "gso_sim_bridge", "sim_bridge", {"start_paused": True}),
             NodeProcess(domain, tmp, "gso_controller", "homeokinetic", {"n_sensors": 3},
                         name="a"),
             NodeProcess(domain, tmp, "gso_controller", "homeokinetic", {"n_sensors": 3},
                         name="b")]
    probe = Probe(domain)
    try:
        assert probe.spin_until(lambda: sorted(n for n, _ in probe.node.
                                               get_node_names_and_namespaces()
                                               if n != "probe" and not n.startswith("_")) ==
                                ["homeokinetic", "homeokinetic", "sim_bridge"], 60)
        yield domain
    finally:
        probe.close()
        for p in procs:
            p.stop()


def ros2(domain, *args, timeout=60):
    return subprocess.run(["ros2", *args], env=ros_env(domain), capture_output=True, text=True,
                          timeout=timeout)


def test_node_list_shows_two_nodes_of_one_name_with_ros2clis_warning(graph):
    res = ros2(graph, "node", "list")
    assert res.stdout.splitlines() == ["/homeokinetic", "/homeokinetic", "/probe",
                                       "/sim_bridge"], res.stdout
    assert res.stderr.strip() == ("WARNING: Be aware that there are nodes in the graph that "
                                  "share an exact name, which can have unintended side effects.")
    assert ros2(graph, "node", "list", "--count-nodes").stdout == "4\n"


LOADS = """
import sys
sys.path.insert(0, {path!r})
from gso_ros2cli.main import main
rc = main({argv!r})
print('rclpy' in sys.modules, rc)
"""


def test_lists_the_daemon_answers_do_not_load_rclpy_and_the_rest_still_do(graph):
    """A list the daemon answers needs no node of its own: rclpy is never loaded (0.4 s
    -> 0.1 s a command); a command that asks the nodes themselves starts one."""
    import sys

    from conftest import REPO
    ros2(graph, "daemon", "start")
    path = str(REPO / "ros_ws/ros2cli_fallback")
    for argv, loads in ((["node", "list"], False), (["topic", "list"], False),
                        (["topic", "type", "/rosout"], False),
                        (["service", "list"], False),
                        (["interface", "show", "std_srvs/srv/SetBool"], False),
                        (["topic", "info", "/rosout"], True),
                        (["param", "get", "/sim_bridge", "start_paused"], True)):
        res = subprocess.run([sys.executable, "-c", LOADS.format(path=path, argv=argv)],
                             env=ros_env(graph), capture_output=True, text=True, timeout=60)
        assert res.stdout.splitlines()[-1:] == [f"{loads} 0"], (argv, res.stdout, res.stderr)

def test_service_call_converts_a_string_as_rosidl_runtime_py_does(graph):
    """bool('yes') is True (the fallback sent False: the bridge resumed instead of
    pausing)."""
    res = ros2(graph, "service", "call", "/sim_bridge/pause", "std_srvs/srv/SetBool",
               "{data: 'yes'}")
    assert res.returncode == 0 and "message='paused'" in res.stdout, res.stdout + res.stderr
    for rate in ("0", "-1", "nan", "inf"):  # (nan: a ValueError traceback in the sleep)
        bad = ros2(graph, "service", "call", "/sim_bridge/pause", "std_srvs/srv/SetBool",
                   "{data: true}", "-r", rate)
        assert bad.returncode == 1 and bad.stderr == "rate must be greater than zero\n", bad
    bad = ros2(graph, "service", "call", "/sim_bridge/pause", "std_srvs/srv/SetBool", "{a: [")
    assert bad.returncode == 1 and bad.stderr.startswith("the values are not YAML"), bad


def daemons(domain: int) -> list[int]:
    from pathlib import Path
    found = []
    for d in Path("/proc").iterdir():
        try:
            cmd = (d / "cmdline").read_bytes()
            env = (d / "environ").read_bytes().split(b"\0")
        except OSError:
            continue
        if b"gso_ros2cli.daemon" in cmd and f"ROS_DOMAIN_ID={domain}".encode() in env:
            found.append(int(d.name))
    return found


def test_commands_started_at_once_share_one_daemon_that_ends_when_idle():
    """(Four commands at once started four daemons; `daemon stop` ended one, the others ran
    on for ever; `daemon status` under LOCALHOST said 'not running'.)"""
    import os
    import time
    domain = fresh_domain()
    env = dict(ros_env(domain), GSO_ROS2CLI_DAEMON_IDLE="8")
    cmds = [subprocess.Popen(["ros2", "node", "list"], env=env, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL) for _ in range(4)]
    for c in cmds:
        c.wait(60)
    assert len(daemons(domain)) == 1, daemons(domain)
    status = subprocess.run(["ros2", "daemon", "status"], capture_output=True, text=True,
                            env=dict(env, ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST"), timeout=30)
    assert status.stdout.strip() == "The daemon is running"
    deadline = time.monotonic() + 30  # idle for 8 s: it ends by itself
    while daemons(domain) and time.monotonic() < deadline:
        time.sleep(0.5)
    assert not daemons(domain)
    assert os.path.exists("/proc")


def test_a_daemon_whose_socket_was_deleted_serves_again_and_is_never_doubled():
    """(A socket deleted from /tmp: every `ros2 node list` then took 11.7 s, for as long as
    the old daemon lived; the lock deleted too, a second daemon started for the domain and
    `daemon stop` stopped only the new one.)"""
    import os
    import time

    from gso_ros2cli.daemon import socket_path
    domain = fresh_domain()
    env = dict(ros_env(domain), GSO_ROS2CLI_DAEMON_IDLE="30")
    path = socket_path(env)
    try:
        subprocess.run(["ros2", "daemon", "start"], env=env, capture_output=True, timeout=30)
        (first,) = daemons(domain)
        os.unlink(path)
        deadline = time.monotonic() + 15  # (it looks every second; a loaded machine: later)
        while not os.path.exists(path) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert os.path.exists(path), "the daemon did not bind its socket again"
        assert subprocess.run(["ros2", "daemon", "status"], env=env, capture_output=True,
                              text=True, timeout=30).stdout.strip() == "The daemon is running"
        assert daemons(domain) == [first]
        # socket and lock gone: a new daemon starts (unless the old one has bound its
        # socket again first); the old one, finding its socket replaced, ends: one remains
        os.unlink(path)
        os.unlink(path + ".lock")
        subprocess.run(["ros2", "daemon", "start"], env=env, capture_output=True, timeout=30)
        deadline = time.monotonic() + 10
        while len(daemons(domain)) != 1 and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(1.5)  # (and stays one)
        assert len(daemons(domain)) == 1, daemons(domain)
        assert subprocess.run(["ros2", "daemon", "status"], env=env, capture_output=True,
                              text=True, timeout=30).stdout.strip() == "The daemon is running"
    finally:
        subprocess.run(["ros2", "daemon", "stop"], env=env, capture_output=True, timeout=30)
    deadline = time.monotonic() + 10
    while daemons(domain) and time.monotonic() < deadline:
        time.sleep(0.2)
    assert not daemons(domain)
