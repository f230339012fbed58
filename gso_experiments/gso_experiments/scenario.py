"""Scenarios: read from the same `params/*.yaml` files the nodes use (one
source of truth for ROS runs and in-process runs)."""

from __future__ import annotations

import copy
import hashlib
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path

from gso_controller import teachers

# What a scenario's figure may show (its params file: scenario: figure: [...]): a panel per
# measure of metrics.py (figures.PANELS draws them), `trajectories` a row of seed-0 paths
FIGURE_ITEMS = ("axis_shares", "behaviour_changes", "teaching_error", "coverage",
                "mean_abs_v", "mean_abs_omega_z", "spin_share", "distance_m", "mean_abs_y",
                "displacement_m", "pair_correlation", "trajectories")
DEFAULT_FIGURE = ("mean_abs_v", "mean_abs_omega_z", "spin_share")


def params_dir() -> Path:
    """`params/` of the source tree, or the installed share/gso_experiments/params."""
    env = os.environ.get("GSO_PARAMS_DIR")
    if env:
        return Path(env)
    src = Path(__file__).resolve().parents[2] / "params"
    if src.is_dir():
        return src
    from ament_index_python.packages import get_package_share_directory
    return Path(get_package_share_directory("gso_experiments")) / "params"


def scenario_names() -> list[str]:
    return sorted(p.stem for p in params_dir().glob("*.yaml"))


@dataclass
class Scenario:
    name: str
    bridge: dict
    controller: dict
    teacher: str  # "none" or a kind of teachers.TEACHERS (the teacher section's kind)
    teacher_params: dict = field(default_factory=dict)
    duration: float = 600.0  # s
    measure_from: float = 0.0  # s
    title: str = ""  # the figure's title ("": the name)
    figure: tuple[str, ...] = DEFAULT_FIGURE  # its panels (FIGURE_ITEMS)
    # s: boundaries of the windows the summary also reports its main measures for (e.g.
    # [0, 300, 1800]: minutes 0-5 and 5-30), besides the whole measured part
    windows: tuple[float, ...] = ()
    # ((start s, eps_c), ...): eps_c from each start on (a reward sweep's control runs,
    # whose learning rate follows the rewarded runs' mean reward factor; sweep.py)
    eps_c_schedule: tuple[tuple[float, float], ...] = ()

    @property
    def robot(self) -> str:
        return self.bridge.get("robot", "spherical")

    def fingerprint(self) -> str:
        """Hash of everything that defines a run except gamma and seed (which a run
        file records by itself): two runs with the same fingerprint, gamma and seed
        are the same run."""
        doc = {"name": self.name, "bridge": {k: v for k, v in self.bridge.items() if k != "seed"},
               "controller": {k: v for k, v in self.controller.items() if k != "gamma"},
               "teacher": self.teacher, "teacher_params": self.teacher_params,
               "duration": self.duration, "measure_from": self.measure_from}
        if self.windows:  # (only then: the fingerprints of the scenarios without stay)
            doc["windows"] = list(self.windows)
        if self.eps_c_schedule:
            doc["eps_c_schedule"] = [list(p) for p in self.eps_c_schedule]
        text = json.dumps(doc, sort_keys=True, default=repr)
        return hashlib.sha256(text.encode()).hexdigest()[:16]

    @property
    def physics(self) -> str:
        return self.bridge.get("physics", "mujoco")

    def with_overrides(self, gamma: float | None = None, minutes: float | None = None,
                       seed: int | None = None, physics: str | None = None) -> Scenario:
        """A copy with gamma, length, seed or physics engine changed; ValueError for values
        a run cannot have (gamma outside [0, 100] or not finite, minutes not > 0, seed < 0,
        an unknown engine)."""
        check_overrides(gamma, minutes, seed)
        s = copy.deepcopy(self)
        if physics is not None:
            from gso_sim_bridge.robots import PHYSICS
            if physics not in PHYSICS:
                raise ValueError(f"physics must be one of {', '.join(PHYSICS)}, got {physics!r}")
            s.bridge["physics"] = physics
        if gamma is not None:
            s.controller["gamma"] = float(gamma) + 0.0
        if minutes is not None:
            scale = 60.0 * minutes / s.duration
            s.duration = 60.0 * minutes
            # keep the protocol's proportions (e.g. the 10 of 60 min without guidance)
            s.measure_from *= scale
            s.windows = tuple(w * scale for w in s.windows)
            s.eps_c_schedule = tuple((t * scale, e) for t, e in s.eps_c_schedule)
            if "guidance_start" in s.controller:
                s.controller["guidance_start"] *= scale
        if seed is not None:
            s.bridge["seed"] = int(seed)
        return s


MAX_SEED = 2**31 - 1


def check_overrides(gamma=None, minutes=None, seed=None) -> None:
    """ValueError with the reason for a gamma, length or seed no run can have."""
    from gso_controller.homeokinesis import validate_param
    if gamma is not None:
        validate_param("gamma", gamma)
    if minutes is not None and not (isinstance(minutes, (int, float)) and math.isfinite(minutes)
                                    and minutes > 0):
        raise ValueError(f"minutes must be a finite number > 0, got {minutes}")
    if seed is not None and not (isinstance(seed, int) and 0 <= seed <= MAX_SEED):
        raise ValueError(f"seed must be an integer in 0..{MAX_SEED}, got {seed}")


def node_parameters(sections: dict | None = None) -> dict[str, dict]:
    """The parameter table (name -> Param) of each node a params file may configure, from
    the nodes' ROS-free schemas (no rclpy here); sections: the file's values by node (the
    controller's table follows its `controller` and a derived default)."""
    from gso_controller import controller_params
    from gso_sim_bridge.bridge_params import PARAMS as BRIDGE
    sections = sections or {}
    given = sections.get("homeokinetic", {})
    try:
        controller = controller_params.schema(given if isinstance(given, dict) else {})
    except ValueError:
        controller = controller_params.schema()  # (the bad value is reported per key)
    taught = sections.get("teacher")
    kind = taught.get("kind", teachers.NONE) if isinstance(taught, dict) else teachers.NONE
    try:
        teacher = teachers.node_params(kind if isinstance(kind, str) else teachers.NONE)
    except ValueError:
        teacher = teachers.node_params()  # (the bad kind is reported as its key)
    tables = {"homeokinetic": controller, "sim_bridge": BRIDGE, "teacher": teacher}
    return {node: {p.name: p for p in table} for node, table in tables.items()}


SCENARIO_KEYS = {"duration": float, "measure_from": float, "title": str, "figure": list,
                 "windows": "seconds"}
ROS_OWN = {"use_sim_time"}  # declared by rclpy itself on every node


def _check_value(where: str, spec, value) -> None:
    try:
        spec.check(value)  # as the node would (an integer stands for a double)
    except ValueError as exc:
        raise ValueError(f"{where}: {exc}") from None


WILDCARD = "**"  # a `/**:` section: every node that has the parameter (ROS 2 params files)


def _node_of(key) -> str:
    """The node a params-file key names: `/homeokinetic`, `/**/homeokinetic` and
    `homeokinetic` are one; `/**` is WILDCARD."""
    return str(key).removeprefix("/**/").lstrip("/")


def _sections(doc, path: Path) -> dict[str, dict]:
    """{node: parameters} of a ROS params file, every key and value checked against
    the nodes' parameter tables (a misspelled key is an error, not a default). A `/**`
    section gives each of its parameters to every node that has it; sections apply in
    the file's order, a later value replacing an earlier one (as rclpy reads them)."""
    if not isinstance(doc, dict) or not doc:
        raise ValueError(f"{path}: not a ROS parameter file (expected a mapping "
                         "'<node>: {ros__parameters: ...}')")
    for key, body in doc.items():
        if not (isinstance(body, dict) and set(body) == {"ros__parameters"}
                and isinstance(body["ros__parameters"], dict)):
            raise ValueError(f"{path}: '{key}' must hold exactly 'ros__parameters: {{...}}'")
    given: dict[str, dict] = {}  # (what the tables follow: the teacher's kind, ...)
    for key, body in doc.items():
        node = _node_of(key)
        for target in (("homeokinetic", "sim_bridge", "teacher") if node == WILDCARD
                       else (node,)):
            given.setdefault(target, {}).update(body["ros__parameters"])
    tables = node_parameters(given)
    out: dict[str, dict] = {}
    named = set()
    for key, body in doc.items():
        node = _node_of(key)
        if node not in (WILDCARD, "scenario") and node not in tables:
            raise ValueError(f"{path}: unknown node '{key}' (known: scenario, "
                             f"{', '.join(sorted(tables))}, /**)")
        if node in named:
            raise ValueError(f"{path}: node '{node}' appears twice")
        if node != WILDCARD:
            named.add(node)
        for name, value in body["ros__parameters"].items():
            where = f"{path}: {node if node != WILDCARD else key}"
            if node == "scenario":
                _check_scenario_key(where, name, value)
                targets = ["scenario"]
            elif node == WILDCARD:
                targets = [n for n in tables if name in tables[n] or name in ROS_OWN]
                if not targets:
                    known = sorted({k for table in tables.values() for k in table})
                    close = [k for k in known if _similar(k, name)]
                    hint = f" (did you mean '{close[0]}'?)" if close else ""
                    raise ValueError(f"{where}: no node has a parameter '{name}'{hint}")
            elif name in tables[node] or name in ROS_OWN:
                targets = [node]
            else:
                close = [k for k in tables[node] if _similar(k, name)]
                hint = f" (did you mean '{close[0]}'?)" if close else ""
                raise ValueError(f"{where}: unknown parameter '{name}'{hint}")
            for target in targets:
                if target in tables and name in tables[target]:
                    _check_value(f"{path}: {target}", tables[target][name], value)
                out.setdefault(target, {})[name] = value
    return out


def _check_scenario_key(where: str, name: str, value) -> None:
    """ValueError unless `name: value` is a valid key of the `scenario` section."""
    if name == "teacher":  # (the form of earlier versions)
        raise ValueError(f"{where}: the teacher is a section of its own: "
                         f"'/**/teacher: {{ros__parameters: {{kind: {value}, "
                         "...}}' (with its parameters)")
    if name not in SCENARIO_KEYS:
        raise ValueError(f"{where}: unknown parameter '{name}' (known: "
                         f"{', '.join(SCENARIO_KEYS)})")
    kind = SCENARIO_KEYS[name]
    if kind is float and not (isinstance(value, (int, float)) and not isinstance(value, bool)
                              and math.isfinite(value) and value >= 0):
        raise ValueError(f"{where}: {name} must be a finite number >= 0, got {value!r}")
    if kind is str and not isinstance(value, str):
        raise ValueError(f"{where}: {name} must be a string, got {value!r}")
    if kind == "seconds" and not (isinstance(value, list) and len(value) >= 2 and all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in value) and list(value) == sorted(set(value)) and value[0] >= 0):
        raise ValueError(f"{where}: {name} must be a list of two or more increasing times "
                         f">= 0, s; got {value!r}")
    if kind is list and not (isinstance(value, list) and value and all(
            v in FIGURE_ITEMS for v in value)):
        raise ValueError(f"{where}: {name} must be a list of "
                         f"{', '.join(FIGURE_ITEMS)}; got {value!r}")


def _similar(a: str, b: str) -> bool:
    import difflib
    return difflib.SequenceMatcher(None, a, b).ratio() >= 0.75


def read_params_file(path: Path) -> dict[str, dict]:
    """{node: parameters} of a ROS params file, every key checked (see _sections); any
    file: a scenario, or one that only changes some parameters of one (given after it)."""
    from gso_msgs_py.params_yaml import ParamsFileError, load_params_text
    try:
        doc = load_params_text(Path(path).read_text())
    except ParamsFileError as exc:  # (what the nodes' rcl would refuse too)
        raise ValueError(f"{path}: {exc}") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise ValueError(f"{path}: cannot read it as YAML: {' '.join(str(exc).split())}") \
            from None
    return _sections(doc, Path(path))


def load_scenario(name_or_path: str) -> Scenario:
    path = Path(name_or_path)
    if not path.suffix:  # a name: params/<name>.yaml, or a variant in params/variants/
        path = params_dir() / f"{name_or_path}.yaml"
        if not path.is_file() and (params_dir() / "variants" / path.name).is_file():
            path = params_dir() / "variants" / path.name
    if not path.is_file():
        raise FileNotFoundError(f"no scenario {name_or_path!r}: {path} does not exist "
                                f"(known: {', '.join(scenario_names())})")
    sections = read_params_file(path)
    meta = sections.get("scenario", {})
    taught = dict(sections.get("teacher", {}))
    teacher = taught.pop("kind", teachers.NONE)
    taught.pop("mode", None)  # (the node's QoS, not the teacher's)
    if "sim_bridge" not in sections:
        raise ValueError(f"{path}: no sim_bridge section: which robot?")
    duration = float(meta.get("duration", 600.0))
    measure_from = float(meta.get("measure_from", 0.0))
    if duration <= 0 or measure_from >= duration:
        raise ValueError(f"{path}: need duration > 0 and measure_from < duration, got "
                         f"{duration:g} and {measure_from:g}")
    return Scenario(name=path.stem, bridge=sections["sim_bridge"],
                    controller=sections.get("homeokinetic", {}), teacher=teacher,
                    teacher_params=taught, duration=duration, measure_from=measure_from,
                    title=meta.get("title", ""),
                    figure=tuple(meta.get("figure", DEFAULT_FIGURE)),
                    windows=tuple(float(w) for w in meta.get("windows", ())))
