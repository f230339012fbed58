"""The ros2 command line against one small graph, started once for the module (the
checks only read it or touch what they own): a paused bridge and two controllers of one
name. Each expectation is what Jazzy's ros2cli answers on the same graph."""
from __future__ import annotations

import subprocess

import pytest
from rosproc import NodeProcess, Probe, fresh_domain, ros_env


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
                                               if n != "probe") ==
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


def test_service_call_converts_a_string_as_rosidl_runtime_py_does(graph):
    """bool('yes') is True (the fallback sent False: the bridge resumed instead of
    pausing)."""
    res = ros2(graph, "service", "call", "/sim_bridge/pause", "std_srvs/srv/SetBool",
               "{data: 'yes'}")
    assert res.returncode == 0 and "message='paused'" in res.stdout, res.stdout + res.stderr
