"""ros2 launch <package> <file> [name:=value ...] | ros2 launch <path> [...]

The ROS 2 YAML launch format, the subset our launch files use: `launch`,
`arg` (name, default, description), `node` (pkg, exec, name, namespace,
param (inline name/value and `from:` files), remap, args, output),
`include` (file, arg), and the substitutions $(var x), $(find-pkg-share p),
$(env X [default]). Each process's output is prefixed with its name; SIGINT,
SIGTERM or SIGHUP stops every process (SIGINT, then SIGTERM, then SIGKILL) and
leaves no orphan; a launcher killed outright (SIGKILL) takes its nodes with it
(each gets SIGTERM through the parent-death signal and saves its state).
"""

from __future__ import annotations

import os
import re
import signal
import subprocess
import sys
import threading
import time

import yaml
from ament_index_python.packages import (
    PackageNotFoundError,
    get_package_prefix,
    get_package_share_directory,
)

from .common import CliError

SUBST = re.compile(r"\$\(([a-z-]+)\s*([^)]*)\)")


def add_parser(sub):
    p = sub.add_parser("launch", help="Run a launch file")
    p.add_argument("package_or_file")
    p.add_argument("launch_file_or_args", nargs="*")
    p.add_argument("-s", "--show-args", action="store_true")
    p.set_defaults(func=main)


def substitute(text, args: dict):
    if not isinstance(text, str):
        return text

    def one(m):
        kind, rest = m.group(1), m.group(2).strip()
        if kind == "var":
            if rest not in args:
                raise CliError(f"launch: argument '{rest}' is not declared")
            return str(args[rest])
        if kind == "find-pkg-share":
            try:
                return get_package_share_directory(rest)
            except (PackageNotFoundError, ValueError):
                raise CliError(f"launch: package '{rest}' not found") from None
        if kind == "env":
            name, _, default = rest.partition(" ")
            return os.environ.get(name, default)
        raise CliError(f"launch: unsupported substitution $({kind} ...)")
    return SUBST.sub(one, text)


def _yaml_value(text: str):
    """A substituted string back to its YAML type, as launch does for parameters."""
    if text == "":
        return ""
    try:
        return yaml.safe_load(text) if isinstance(text, str) else text
    except yaml.YAMLError:
        return text


def _ros_value(value) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, str):
        return value or "''"
    return yaml.safe_dump(value, default_flow_style=True).strip().removesuffix("...").strip()


def collect(path: str, cli_args: dict, entities: list, shown: list | None = None) -> None:
    """Resolve a launch file (and its includes) into node entities."""
    try:
        with open(path) as f:
            doc = yaml.safe_load(f)
    except OSError as exc:
        raise CliError(f"launch: cannot read {path}: {exc}") from None
    if not isinstance(doc, dict) or "launch" not in doc:
        raise CliError(f"launch: {path} is not a YAML launch file (no 'launch' key)")
    args: dict = {}
    for item in doc["launch"] or []:
        (kind, body), = item.items()
        if kind == "arg":
            name = body["name"]
            if shown is not None:
                shown.append((name, body.get("default"), body.get("description", "")))
            if name in cli_args:
                args[name] = cli_args[name]
            elif "default" in body:
                args[name] = substitute(str(body["default"]), args)
            elif shown is None:
                raise CliError(f"launch: required argument '{name}' not given "
                               f"(use {name}:=<value>)")
        elif kind == "node":
            entities.append(_node(body, args))
        elif kind == "include":
            inc = {a["name"]: substitute(str(a["value"]), args) for a in body.get("arg", [])}
            collect(substitute(body["file"], args), inc, entities, shown)
        else:
            raise CliError(f"launch: unsupported entity '{kind}' in {path}")


def _node(body: dict, args: dict) -> dict:
    pkg, exe = substitute(body["pkg"], args), substitute(body["exec"], args)
    try:
        path = os.path.join(get_package_prefix(pkg), "lib", pkg, exe)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"launch: package '{pkg}' not found") from None
    if not os.access(path, os.X_OK):
        raise CliError(f"launch: executable '{exe}' not found in package '{pkg}'")
    cmd = [path, *substitute(str(body.get("args", "")), args).split(), "--ros-args"]
    name = substitute(body.get("name", exe), args)
    if "name" in body:
        cmd += ["-r", f"__node:={name}"]
    if "namespace" in body:
        cmd += ["-r", f"__ns:=/{substitute(body['namespace'], args).strip('/')}"]
    for p in body.get("param", []):
        if "from" in p:
            cmd += ["--params-file", substitute(p["from"], args)]
        else:
            value = _yaml_value(substitute(p["value"], args)) if isinstance(p["value"], str) \
                else p["value"]
            cmd += ["-p", f"{p['name']}:={_ros_value(value)}"]
    for r in body.get("remap", []):
        cmd += ["-r", f"{substitute(r['from'], args)}:={substitute(r['to'], args)}"]
    return {"name": name, "cmd": cmd}


def _pump(stream, label: str) -> None:
    for line in iter(stream.readline, b""):
        sys.stdout.write(f"[{label}] {line.decode(errors='replace')}")
        sys.stdout.flush()


def main(args) -> int:
    target, rest = args.package_or_file, list(args.launch_file_or_args)
    if os.path.isfile(target):
        path = target
    else:
        if not rest:
            raise CliError("launch: give <package> <launch file> or a path to a launch file")
        try:
            share = get_package_share_directory(target)
        except (PackageNotFoundError, ValueError):
            raise CliError(f"Package '{target}' not found") from None
        name = rest.pop(0)
        path = os.path.join(share, "launch", name)
        if not os.path.isfile(path):
            raise CliError(f"file '{name}' was not found in the share directory of "
                           f"package '{target}' which is at '{share}'")
    cli_args = {}
    for item in rest:
        if ":=" not in item:
            raise CliError(f"launch: malformed launch argument '{item}', expected name:=value")
        k, v = item.split(":=", 1)
        cli_args[k] = v
    entities: list = []
    if args.show_args:
        shown: list = []
        collect(path, cli_args, entities, shown)
        print("Arguments (pass arguments as '<name>:=<value>'):")
        for name, default, desc in shown:
            print(f"\n    '{name}':\n        {desc or 'no description given'}\n"
                  f"        (default: '{default}')")
        return 0
    collect(path, cli_args, entities)
    return supervise(entities)


def _die_with_parent() -> None:
    """In the child before exec: SIGTERM when the launcher dies, even by SIGKILL
    (Linux prctl PR_SET_PDEATHSIG), so no node is left running under PID 1."""
    import ctypes
    libc = ctypes.CDLL(None, use_errno=True)
    libc.prctl(1, signal.SIGTERM, 0, 0, 0)  # 1 = PR_SET_PDEATHSIG
    if os.getppid() == 1:  # the launcher died before prctl took effect
        os._exit(1)


def supervise(entities: list[dict]) -> int:
    stop = threading.Event()

    def on_signal(signum, frame):
        stop.set()
    # Ctrl-C, a service manager's SIGTERM and a closed terminal's SIGHUP all stop the launch
    for sig in (signal.SIGINT, signal.SIGTERM, signal.SIGHUP):
        signal.signal(sig, on_signal)
    procs = []
    counts: dict[str, int] = {}
    for ent in entities:
        counts[ent["name"]] = counts.get(ent["name"], 0) + 1
        label = f"{ent['name']}-{len(procs) + 1}"
        p = subprocess.Popen(ent["cmd"], stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                             start_new_session=True, preexec_fn=_die_with_parent,
                             env={**os.environ, "PYTHONUNBUFFERED": "1"})
        print(f"[INFO] [launch]: process started with pid [{p.pid}] ({label})", flush=True)
        threading.Thread(target=_pump, args=(p.stdout, label), daemon=True).start()
        procs.append((label, p))
    while not stop.is_set() and any(p.poll() is None for _, p in procs):
        stop.wait(0.1)
    code = 0
    for sig, wait in ((signal.SIGINT, 10.0), (signal.SIGTERM, 5.0), (signal.SIGKILL, 5.0)):
        alive = [(label, p) for label, p in procs if p.poll() is None]
        if not alive:
            break
        for _label, p in alive:
            try:
                os.killpg(p.pid, sig)
            except ProcessLookupError:
                pass
        end = time.monotonic() + wait
        while time.monotonic() < end and any(p.poll() is None for _, p in alive):
            time.sleep(0.05)
    for label, p in procs:
        rc = p.wait()
        if rc not in (0, -signal.SIGINT):
            code = 1
        print(f"[INFO] [{label}]: process has finished cleanly [pid {p.pid}]" if rc == 0 else
              f"[ERROR] [{label}]: process has died [pid {p.pid}, exit code {rc}]", flush=True)
    return code
