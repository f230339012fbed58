"""Entry point: `ros2 <command> ...` for the subset this fallback implements."""

from __future__ import annotations

import argparse
import os
import sys

from .errors import CliError

COMMANDS = "run, launch, param, topic, node, service, interface, bag"
# module -> (its parser-registering function, the commands it registers)
MODULES = {"param": ("add_parser", ("param",)), "topic": ("add_parser", ("topic",)),
           "misc": ("add_parsers", ("node", "service", "interface", "pkg")),
           "launch": ("add_parser", ("launch",)), "bag": ("add_parser", ("bag",)),
           "daemon": ("add_parser", ("daemon",))}
VERB_MODULES = {command: module for module, (_, commands) in MODULES.items()
                for command in commands}


def run_executable(argv: list[str]) -> int:
    """ros2 run <package> <executable> [args]: found through the ament index."""
    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    if len(argv) < 2:
        print("usage: ros2 run [-h] package_name executable_name ...", file=sys.stderr)
        return 2
    pkg, exe, rest = argv[0], argv[1], argv[2:]
    try:
        prefix = get_package_prefix(pkg)
    except (PackageNotFoundError, ValueError):
        print("Package not found", file=sys.stderr)
        return 1
    path = os.path.join(prefix, "lib", pkg, exe)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        print("No executable found", file=sys.stderr)
        return 1
    os.execv(path, [path, *rest])  # becomes the node: signals reach it directly
    return 0  # not reached


def unsourced() -> str | None:
    """Why this shell cannot run ROS commands (None: it can). The venv's `ros2` run from a
    shell that did not source ros_ws/activate found neither the project's packages nor the
    ament index: every command ended in a ModuleNotFoundError traceback."""
    import importlib.util
    if not os.environ.get("AMENT_PREFIX_PATH"):
        return "AMENT_PREFIX_PATH is not set"
    if importlib.util.find_spec("gso_msgs_py") is None:
        return "the workspace's Python packages are not on the path"
    return None


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    missing = unsourced()
    if missing:
        activate = os.path.join(os.path.dirname(os.path.dirname(os.path.dirname(
            os.path.abspath(__file__)))), "activate")
        print(f"ros2: this shell has no ROS 2 environment ({missing}): run "
              f"'source {activate}' first", file=sys.stderr)
        return 1
    if argv and argv[0] == "run":
        return run_executable(argv[1:])
    parser = argparse.ArgumentParser(prog="ros2", description="ros2 fallback "
                                     f"(commands: {COMMANDS})")
    sub = parser.add_subparsers(dest="command", metavar="Call `ros2 <command> -h`",
                                required=True)
    sub.add_parser("run", help="Run a package specific executable")
    import importlib
    # only the module of the command given is loaded (all of them for `-h` or a command
    # that is not there): `bag` and `launch` cost a command of another verb ~0.1 s
    wanted = VERB_MODULES.get(argv[0]) if argv else None
    for module, (register, _) in MODULES.items():
        if wanted in (None, module):
            getattr(importlib.import_module(f".{module}", __package__), register)(sub)
    args = parser.parse_args(argv)
    try:
        return args.func(args) or 0
    except CliError as exc:
        print(exc, file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        return 0
