"""Scenarios: read from the same `params/*.yaml` files the nodes use (one
source of truth for ROS runs and in-process runs)."""

from __future__ import annotations

import copy
import os
from dataclasses import dataclass, field
from pathlib import Path

import yaml

from gso_controller.guidance import TEACHERS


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
    teacher: str  # one of guidance.TEACHERS
    teacher_params: dict = field(default_factory=dict)
    duration: float = 600.0  # s
    measure_from: float = 0.0  # s

    @property
    def robot(self) -> str:
        return self.bridge.get("robot", "spherical")

    def with_overrides(self, gamma: float | None = None, minutes: float | None = None,
                       seed: int | None = None) -> Scenario:
        s = copy.deepcopy(self)
        if gamma is not None:
            s.controller["gamma"] = float(gamma)
        if minutes is not None:
            scale = 60.0 * minutes / s.duration
            s.duration = 60.0 * minutes
            # keep the protocol's proportions (e.g. the 10 of 60 min without guidance)
            s.measure_from *= scale
            if "guidance_start" in s.controller:
                s.controller["guidance_start"] *= scale
        if seed is not None:
            s.bridge["seed"] = int(seed)
        return s


def load_scenario(name_or_path: str) -> Scenario:
    path = Path(name_or_path)
    if not path.suffix:
        path = params_dir() / f"{name_or_path}.yaml"
    if not path.is_file():
        raise FileNotFoundError(f"no scenario {name_or_path!r}: {path} does not exist "
                                f"(known: {', '.join(scenario_names())})")
    doc = yaml.safe_load(path.read_text()) or {}

    def section(key):  # node keys as rcl accepts them: `name`, `/name` or `/**/name`
        for k in (f"/**/{key}", key, f"/{key}"):
            if k in doc:
                return dict((doc[k] or {}).get("ros__parameters") or {})
        return {}
    meta = section("scenario")
    teacher = meta.get("teacher", "none")
    if teacher not in TEACHERS:
        raise ValueError(f"{path}: teacher must be one of {TEACHERS}, got {teacher!r}")
    return Scenario(name=path.stem, bridge=section("sim_bridge"),
                    controller=section("homeokinetic"), teacher=teacher,
                    teacher_params=section(teacher) if teacher != "none" else {},
                    duration=float(meta.get("duration", 600.0)),
                    measure_from=float(meta.get("measure_from", 0.0)))
