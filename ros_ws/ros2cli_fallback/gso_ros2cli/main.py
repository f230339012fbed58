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
    """ros2 run [--prefix PREFIX] <package> <executable> [args]: found through the ament
    index, then this process becomes it (signals reach the node directly; ros2run keeps a
    parent process that says "[ros2run]: Process exited with failure N")."""
    import shlex

    from ament_index_python.packages import PackageNotFoundError, get_package_prefix
    parser = argparse.ArgumentParser(prog="ros2 run",
                                     description="Run a package specific executable")
    parser.add_argument("--prefix", help="Prefix command, which should go before the "
                        "executable. Command must be wrapped in quotes if it contains spaces "
                        "(e.g. --prefix 'gdb -ex run --args').")
    parser.add_argument("package_name", help="Name of the ROS package")
    parser.add_argument("executable_name", help="Name of the executable")
    parser.add_argument("argv", nargs=argparse.REMAINDER,
                        help="Pass arbitrary arguments to the executable")
    args = parser.parse_args(argv)
    try:
        prefix = shlex.split(args.prefix or "")
    except ValueError as exc:
        print(f"ros2 run: --prefix {args.prefix!r}: {exc}", file=sys.stderr)
        return 1
    try:
        root = get_package_prefix(args.package_name)
    except (PackageNotFoundError, ValueError):
        print(f"Package '{args.package_name}' not found", file=sys.stderr)
        return 1
    path = os.path.join(root, "lib", args.package_name, args.executable_name)
    if not (os.path.isfile(path) and os.access(path, os.X_OK)):
        print("No executable found", file=sys.stderr)
        return 1
    cmd = [*prefix, path, *args.argv]
    try:
        os.execvp(cmd[0], cmd)  # becomes the node (or the prefix's program)
    except OSError as exc:
        print(f"ros2 run: cannot run {cmd[0]!r}: {exc.strerror}", file=sys.stderr)
        return 1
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
    except BrokenPipeError:  # `ros2 topic echo /x | head`: the reader has gone, quietly
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())  # (or Python's exit flush fails again)
        return 1
