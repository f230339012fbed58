"""The layout's rules, read from the source: no import circle among the project's modules,
and the cores import no ROS (docs/architecture.md)."""
from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest
from conftest import REPO

pytestmark = pytest.mark.light

PACKAGES = {"gso_sim_bridge": "gso_sim_bridge/gso_sim_bridge",
            "gso_controller": "gso_controller/gso_controller",
            "gso_experiments": "gso_experiments/gso_experiments",
            "gso_msgs_py": "gso_msgs_py/gso_msgs_py",
            "gso_ros2cli": "ros_ws/ros2cli_fallback/gso_ros2cli"}
# the ROS-free cores: neither they nor what they import (of ours) imports rclpy or messages
CORES = ("gso_sim_bridge.robots", "gso_sim_bridge.registry", "gso_sim_bridge.mujoco_robots",
         "gso_sim_bridge.ode_robots", "gso_sim_bridge.mjcf_robot", "gso_sim_bridge.bridge_params",
         "gso_controller.homeokinesis", "gso_controller.teachers", "gso_controller.guidance",
         "gso_controller.intake", "gso_controller.state_file", "gso_experiments.runner",
         "gso_experiments.sweep", "gso_experiments.scenario")
ROS = ("rclpy", "sensor_msgs", "std_msgs", "std_srvs", "nav_msgs", "diagnostic_msgs",
       "builtin_interfaces", "rosgraph_msgs", "geometry_msgs", "visualization_msgs")


def modules() -> dict[str, Path]:
    out = {}
    for pkg, folder in PACKAGES.items():
        for f in (REPO / folder).glob("*.py"):
            out[pkg if f.stem == "__init__" else f"{pkg}.{f.stem}"] = f
    return out


def imports(name: str, path: Path, known: dict) -> tuple[set[str], set[str]]:
    """(the project's modules `name` imports anywhere in its file - at the top or in a
    function -, the outside top-level packages it imports)."""
    pkg = name.split(".")[0]
    ours, outside = set(), set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                names = ([f"{pkg}.{node.module}"] if node.module else
                         [f"{pkg}.{a.name}" for a in node.names])
            else:
                names = [node.module, *(f"{node.module}.{a.name}" for a in node.names)]
        else:
            continue
        for n in names:
            if n in known:
                ours.add(n)
            elif n.split(".")[0] not in PACKAGES:
                outside.add(n.split(".")[0])
    ours.discard(name)
    return ours, outside


def graph() -> tuple[dict, dict]:
    known = modules()
    edges, outside = {}, {}
    for name, path in known.items():
        edges[name], outside[name] = imports(name, path, known)
    return edges, outside


def circles(edges: dict) -> list[list[str]]:
    """The strongly connected parts of more than one module (Tarjan)."""
    index, low, stack, on, found = {}, {}, [], set(), []
    counter = [0]

    def visit(v):
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on.add(v)
        for w in edges[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            part = []
            while True:
                w = stack.pop()
                on.discard(w)
                part.append(w)
                if w == v:
                    break
            if len(part) > 1:
                found.append(sorted(part))
    limit = sys.getrecursionlimit()
    sys.setrecursionlimit(max(limit, 10_000))
    try:
        for v in edges:
            if v not in index:
                visit(v)
    finally:
        sys.setrecursionlimit(limit)
    return found


def test_no_module_of_ours_imports_itself_through_others():
    """(robots.py, the base of the engines, was also their factory: robots -> mujoco_robots
    / ode_robots / mjcf_robot -> robots. The factory is registry.py now.)"""
    edges, _ = graph()
    assert len(edges) > 50
    assert circles(edges) == []
    # and the check finds one where there is one
    assert circles({**edges, "gso_sim_bridge.robots": edges["gso_sim_bridge.robots"] | {
        "gso_sim_bridge.mujoco_robots"}}) != []


def test_the_cores_import_no_ros():
    edges, outside = graph()
    for core in CORES:
        seen, todo = set(), [core]
        while todo:  # everything of ours the core reaches
            m = todo.pop()
            if m not in seen:
                seen.add(m)
                todo += edges[m]
        ros = {(m, o) for m in seen for o in outside[m] if o in ROS}
        assert not ros, (core, sorted(ros))
