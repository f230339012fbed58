"""Every node's parameters: a parameter it does not have is refused at start with the
closest name it does have (a misspelled key must not run with the default), a params file
rcl cannot use is one line, exit 2. Nodes in-process on a private Context where the
process itself is not under test."""
from __future__ import annotations

import subprocess
import sys

import pytest
import rclpy
import rclpy.node
from conftest import REPO
from rosproc import fresh_domain, ros_env

from gso_msgs_py.node_params import StartupError

pytestmark = pytest.mark.light  # one process at a time (conftest: may run beside solo tests)


def build(cls, args, **kw):
    ctx = rclpy.Context()
    rclpy.init(context=ctx, args=["node", "--ros-args", *args], domain_id=fresh_domain())
    try:
        node = cls(context=ctx, **kw)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


def nodes():
    from gso_controller.controller_node import HomeokineticNode
    from gso_controller.teacher_nodes import TeacherNode
    from gso_sim_bridge.bridge_node import SimBridge
    return {"homeokinetic": (HomeokineticNode, ["-p", "n_sensors:=2"], {}),
            "sim_bridge": (SimBridge, [], {}),
            "teacher": (TeacherNode, ["-p", "kind:=motor_teacher"], {})}


@pytest.mark.parametrize("name, typo, meant", [("homeokinetic", "gama", "gamma"),
                                               ("sim_bridge", "physcis", "physics"),
                                               ("teacher", "amplitud", "amplitude")])
def test_a_misspelled_parameter_is_refused_with_the_name_meant(name, typo, meant):
    cls, args, kw = nodes()[name]
    with pytest.raises(StartupError, match=f"unknown parameter '{typo}' \\(did you mean "
                                           f"'{meant}'\\?\\)"):
        build(cls, [*args, "-p", f"{typo}:=0.5"], **kw)


def test_a_misspelled_key_in_a_params_file_is_refused_too(tmp_path):
    cls, args, kw = nodes()["homeokinetic"]
    f = tmp_path / "p.yaml"
    f.write_text("/**/homeokinetic:\n  ros__parameters:\n    n_sensors: 2\n    eps_cc: 0.1\n")
    with pytest.raises(StartupError, match="'eps_cc' \\(did you mean 'eps_c'\\?\\)"):
        build(cls, ["--params-file", str(f)], **kw)


def test_a_params_file_for_every_node_and_ros_own_parameters_are_accepted():
    cls, args, kw = nodes()["homeokinetic"]
    build(cls, ["--params-file", str(REPO / "params" / "spherical_distal.yaml"), "-p",
                "use_sim_time:=true"], **kw)  # (other nodes' sections do not reach it)


@pytest.mark.parametrize("content, says", [(None, "No such file or directory"),
                                           (b"\x7fELF\x02\x01\x00\xff\xfe", "not a text"),
                                           (b"- a\n- b\n", "not a ROS parameter file"),
                                           (b"a: [1, 2\n", "not valid YAML"),
                                           (b"/**:\n  ros__parameters: &p {gamma: 0.5}\n"
                                            b"x: {ros__parameters: *p}\n", "anchors"),
                                           (b"a: " + b"[" * 5000 + b"]" * 5000, "nested")])
def test_an_unusable_params_file_is_one_line_exit_2(tmp_path, content, says):
    f = tmp_path / "params.yaml"
    if content is not None:
        f.write_bytes(content)
    for exe in (["gso_controller", "homeokinetic"], ["gso_experiments", "stack"]):
        res = subprocess.run(["ros2", "run", *exe, "--ros-args", "--params-file", str(f)],
                             env=ros_env(fresh_domain()), capture_output=True, text=True,
                             timeout=60)
        assert res.returncode == 2, res.stderr
        assert res.stderr.strip().splitlines() == [f"[ERROR] --params-file {f}: {says}"] or \
            (says in res.stderr and len(res.stderr.strip().splitlines()) == 1), res.stderr


def test_the_one_process_stack_refuses_a_parameter_none_of_its_nodes_has():
    res = subprocess.run(["ros2", "run", "gso_experiments", "stack", "--ros-args",
                          "--params-file", str(REPO / "params" / "spherical_distal.yaml"),
                          "-p", "gama:=0.5", "-p", "seed:=3"],
                         env=ros_env(fresh_domain()), capture_output=True, text=True,
                         timeout=60)
    assert res.returncode == 2 and "unknown parameter 'gama' (did you mean 'gamma'?)" in \
        res.stderr, res.stderr
    assert sys.executable


def rclpy_overrides(node_name: str, files: list) -> dict:
    """What rclpy itself gives a node of this name from these params files (the oracle)."""
    ctx = rclpy.Context()
    args = ["x", "--ros-args", *[a for f in files for a in ("--params-file", str(f))]]
    rclpy.init(context=ctx, args=args, domain_id=fresh_domain())
    try:
        node = rclpy.node.Node(node_name, context=ctx)
        try:
            return {k: p.value for k, p in node._parameter_overrides.items()}
        finally:
            node.destroy_node()
    finally:
        rclpy.try_shutdown(context=ctx)


@pytest.mark.parametrize("wildcard_last", [False, True])
def test_a_wildcard_section_reaches_every_node_with_the_parameter_in_file_order(
        tmp_path, wildcard_last):
    """`/**:` (every node) as rclpy reads it: a later section replaces an earlier value.
    (The runner and the stack refused the file: "unknown node '/**'".)"""
    from gso_experiments.scenario import ROS_OWN, node_parameters, read_params_file
    wild = "/**:\n  ros__parameters:\n    gamma: 0.5\n    use_sim_time: true\n"
    own = "homeokinetic:\n  ros__parameters:\n    gamma: 0.2\n"
    f = tmp_path / "p.yaml"
    f.write_text(own + wild if wildcard_last else wild + own)
    sections = read_params_file(f)
    tables = node_parameters()
    for node in ("homeokinetic", "sim_bridge"):  # (rclpy hands a node every wildcard name)
        assert sections[node] == {k: v for k, v in rclpy_overrides(node, [f]).items()
                                  if k in tables[node] or k in ROS_OWN}, node
    assert sections["homeokinetic"]["gamma"] == (0.5 if wildcard_last else 0.2)
    assert sections["sim_bridge"] == {"use_sim_time": True}  # (the bridge has no gamma)
    f.write_text("/**:\n  ros__parameters:\n    gama: 0.5\n")
    with pytest.raises(ValueError, match="no node has a parameter 'gama' \\(did you mean "
                                         "'gamma'\\?\\)"):
        read_params_file(f)


def test_a_node_ignores_a_wildcard_name_it_lacks_and_refuses_a_typo_in_its_own_section(
        tmp_path, monkeypatch):
    """A `/**` section speaks to every node: the bridge has no gamma and ignores it, as ROS
    nodes do (it refused to start: "unknown parameter 'gamma'")."""
    cls, args, kw = nodes()["sim_bridge"]
    f = tmp_path / "p.yaml"
    f.write_text("/**:\n  ros__parameters:\n    gamma: 0.5\n")
    # (a node reads the names of wildcard sections from its command line's params files)
    monkeypatch.setattr(sys, "argv", ["sim_bridge", "--ros-args", "--params-file", str(f)])
    build(cls, ["--params-file", str(f)], **kw)  # starts
    f.write_text("/**:\n  ros__parameters:\n    gamma: 0.5\n"
                 "sim_bridge:\n  ros__parameters:\n    gamma: 0.5\n")
    with pytest.raises(StartupError, match="unknown parameter 'gamma'"):
        build(cls, ["--params-file", str(f)], **kw)


def test_the_stack_takes_a_second_params_file_that_changes_a_few_parameters(tmp_path):
    """(It asked every params file for a whole scenario: "no sim_bridge section".)"""
    overlay = tmp_path / "mine.yaml"
    overlay.write_text("/**:\n  ros__parameters:\n    gamma: 0.05\n")
    env = ros_env(fresh_domain())
    p = subprocess.Popen(["ros2", "run", "gso_experiments", "stack", "--ros-args",
                          "--params-file", str(REPO / "params" / "spherical_distal.yaml"),
                          "--params-file", str(overlay)],
                         env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        got = subprocess.run(["ros2", "param", "get", "/homeokinetic", "gamma"], env=env,
                             capture_output=True, text=True, timeout=60)
        for _ in range(20):  # (the stack may still be starting)
            if "Double value is" in got.stdout or p.poll() is not None:
                break
            got = subprocess.run(["ros2", "param", "get", "/homeokinetic", "gamma"], env=env,
                                 capture_output=True, text=True, timeout=60)
        assert got.stdout.strip() == "Double value is: 0.05", (got.stdout, got.stderr)
    finally:
        p.send_signal(2)
        out = p.communicate(timeout=60)[0]
    assert p.returncode == 0, out


def test_the_launch_files_run_arguments_default_to_the_nodes_own_defaults():
    """scenario.launch.yaml's run arguments (mode, physics, seed, ...) are passed to the
    nodes as parameters: their defaults must be the parameter tables' (one owner)."""
    import yaml
    from gso_ros2cli.launch import _yaml_value

    from gso_controller import controller_params
    from gso_sim_bridge.bridge_params import PARAMS as BRIDGE
    doc = yaml.safe_load((REPO / "gso_experiments/launch/scenario.launch.yaml").read_text())
    args = {e["arg"]["name"]: e["arg"].get("default") for e in doc["launch"] if "arg" in e}
    tables = {p.name: p.default for p in (*controller_params.schema(), *BRIDGE)}
    passed = {}
    for e in doc["launch"]:
        for item in e.get("node", {}).get("param", []):
            if "value" in item and item["value"].startswith("$(var "):
                passed[item["name"]] = item["value"][len("$(var "):-1]
    checked = 0
    for param, arg in passed.items():
        if param in tables and param != "gamma":
            assert _yaml_value(args[arg]) == tables[param], (param, args[arg], tables[param])
            checked += 1
    assert checked >= 6, passed
    assert args["gamma"] == ""  # (not given: the params file's)


def test_a_damaged_state_file_that_cannot_be_set_aside_is_one_line_and_left_untouched():
    """/proc/version reads as an empty file (damaged) and cannot be renamed, as a damaged
    file in a read-only folder: a FileNotFoundError / PermissionError traceback before."""
    cls, args, kw = nodes()["homeokinetic"]
    with pytest.raises(StartupError, match="state_file /proc/version is damaged .* cannot be "
                                           "kept aside as version.corrupt.N"):
        build(cls, [*args, "-p", "state_file:=/proc/version"], **kw)
