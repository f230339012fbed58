"""ros2 launch <package> <file> [name:=value ...] | ros2 launch <path> [...]

The ROS 2 YAML launch frontend's common vocabulary, read as launch/launch_ros (Jazzy)
read it: `arg` (name, default, description, choice), `let`, `group` (scoped, forwarding,
keep, children), `timer` (period, children), `push-ros-namespace`, `include` (file, arg;
not scoped), `node` (pkg, exec, exec_name, name, namespace, output, args, ros_args,
param with name/value/type, nested params and `from:` files (allow_substs), remap, env),
`executable` (cmd, cwd, name, output, env, shell), `set_env`, `unset_env`, `append_env`,
`reset_env`, `set_parameter`, `set_remap`, `set_parameters_from_file`, `log` (message);
`if` / `unless` on every entity (true/false/1/0); substitutions $(var NAME [default]),
$(env NAME [default]), $(find-pkg-share), $(find-pkg-prefix), $(eval), $(dirname),
$(filename), $(not/and/or), $(equals), $(not-equals), $(if), $(find-exec),
$(file-content), $(command), nested. Anything else is refused with the file, the line and
the key - never silently ignored. `output`: screen (stdout and stderr to the screen), log
(the default, as in launch: stdout to the launch log file, stderr to the screen and the
log), both. Each process's output is prefixed with its name; SIGINT, SIGTERM or SIGHUP stops every
process (SIGINT, then SIGTERM, then SIGKILL) and leaves no orphan; a launcher killed
outright (SIGKILL) takes its nodes with it (each gets SIGTERM through the parent-death
signal and saves its state).
"""

from __future__ import annotations

import math
import os
import random
import re
import shlex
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

from gso_msgs_py.stops import StopFlag, dies_with_me, on_stop

from .errors import CliError
from .launch_xml import NUMBERS


def add_parser(sub):
    p = sub.add_parser("launch", help="Run a launch file")
    p.add_argument("package_or_file", help="Name of the ROS package which contains the "
                   "launch file, or the path to a launch file")
    p.add_argument("launch_file_or_args", nargs="*", help="Name of the launch file, then "
                   "its arguments: '<name>:=<value>' (for duplicates, last one wins)")
    p.add_argument("-n", "--noninteractive", action="store_true", help="Run the launch "
                   "system non-interactively, with no terminal associated (this launcher "
                   "never reads the terminal: accepted for ros2launch's sake)")
    p.add_argument("-d", "--debug", action="store_true", help="Put the launch system in "
                   "debug mode, provides more verbose output (here: each process's command "
                   "line, environment changes and working folder before it starts).")
    p.add_argument("-p", "--print", "--print-description", action="store_true",
                   help="Print the launch description to the console without launching it "
                   "(here: what the file resolves to: each process with its command line).")
    p.add_argument("-s", "--show-args", "--show-arguments", action="store_true",
                   help="Show arguments that may be given to the launch file.")
    p.add_argument("-a", "--show-all-subprocesses-output", action="store_true",
                   help="Show all launched subprocesses' output by overriding their output "
                   "configuration using the OVERRIDE_LAUNCH_PROCESS_OUTPUT envvar.")
    p.add_argument("--launch-prefix", help="Prefix command, which should go before all "
                   "executables. Command must be wrapped in quotes if it contains spaces "
                   "(e.g. --launch-prefix 'xterm -e gdb -ex run --args').")
    p.add_argument("--launch-prefix-filter", help="Regex pattern for filtering which "
                   "executables the --launch-prefix is applied to by matching the "
                   "executable name.")
    p.set_defaults(func=main)


class LineLoader(yaml.SafeLoader):
    """YAML with the line of every mapping (key '__line__'), for errors that point there."""

    def construct_mapping(self, node, deep=False):
        mapping = super().construct_mapping(node, deep=deep)
        mapping["__line__"] = node.start_mark.line + 1
        return mapping


class Scope:
    """Launch configurations (the values of $(var ...)), the environment for processes
    and the ROS namespace: a group with scoped: true works on a copy. `params` and
    `remaps`: what set_parameter and set_remap give every node after them (launch
    configurations in launch_ros: a group that does not forward drops them too)."""

    def __init__(self, configs: dict, env: dict, namespace: str = "", delay: float = 0.0,
                 params: list | None = None, remaps: list | None = None,
                 origin_env: dict | None = None, log_dir: str = "",
                 conditional: bool = False):
        self.configs, self.env, self.namespace = configs, env, namespace
        self.log_dir = log_dir  # this launch's log folder ($(launch_log_dir))
        self.conditional = conditional  # (--show-args: inside an entity with if / unless)
        # the environment the launch started with: what a group that does not forward
        # starts from (launch's ResetEnvironment), whatever set_env did outside it
        self.origin_env = dict(env) if origin_env is None else origin_env
        self.delay = delay  # s after the start that a process here starts (timer)
        self.params = [] if params is None else params  # ["-p", "name:=value", ...]
        self.remaps = [] if remaps is None else remaps  # ["-r", "from:=to", ...]

    def child(self, forwarding: bool = True) -> Scope:
        """The scope inside a scoped group. Not forwarding (launch's GroupAction): the
        launch configurations reset (the pushed ROS namespace is one of them in
        launch_ros), the environment back to the launch's own, set_parameter / set_remap
        dropped."""
        if forwarding:
            return Scope(dict(self.configs), dict(self.env), self.namespace, self.delay,
                         list(self.params), list(self.remaps), self.origin_env, self.log_dir,
                         self.conditional)
        return Scope({}, dict(self.origin_env), "", self.delay, [], [], self.origin_env,
                     self.log_dir, self.conditional)


class Where:
    """The file and line an entity comes from, for errors."""

    def __init__(self, path: str, line: int | None):
        self.path, self.line = path, line

    def error(self, text: str) -> CliError:
        at = f"{self.path}:{self.line}" if self.line else self.path
        return CliError(f"launch: {at}: {text}")


def substitute(text, scope: Scope, where: Where):
    """Every $(...) in text replaced (nested substitutions work), parsed as launch's
    frontend grammar reads them: a substitution is `$(name arg arg ...)`, an argument
    either unquoted (no space, quote or parenthesis) or quoted with ' or " (anything but
    that quote, substitutions included: `$(eval "'$(var a)' == ''")`, `$(eval
    'max(1, 2)')`); a backslash escapes the character after it."""
    if not isinstance(text, str):
        return text
    return _value(parse_template(text, where), scope, where)


def describe(text: str, where: Where) -> str:
    """text as launch describes a substitution it has not performed (`-s`):
    'text' + LaunchConfig('x') + FindPackageShare(pkg='p') ..."""
    pieces = parse_template(str(text), where)
    return " + ".join(_describe_piece(piece) for piece in pieces) or "''"


class _Sub(tuple):
    """A parsed substitution: (kind, [argument pieces, ...])."""


def parse_template(text: str, where: Where) -> list:
    """text as pieces: a str (text, escapes read) or a _Sub."""
    out, piece, i = [], [], 0
    while i < len(text):
        if text[i] == "\\" and i + 1 < len(text):
            piece.append(text[i + 1])
            i += 2
        elif text.startswith("$(", i):
            if piece:
                out.append("".join(piece))
                piece = []
            sub, i = _parse_substitution(text, i, where)
            out.append(sub)
        else:
            piece.append(text[i])
            i += 1
    if piece:
        out.append("".join(piece))
    return out


def _parse_substitution(text: str, i: int, where: Where) -> tuple[_Sub, int]:
    """The substitution at text[i] ("$(") and the index after its ")"."""
    j = i + 2
    name_end = j
    while name_end < len(text) and (text[name_end].isalnum() or text[name_end] in "_-"):
        name_end += 1
    kind, j, args = text[j:name_end], name_end, []
    if not kind:
        raise where.error(f"a substitution needs a name: {text[i:i + 40]!r}")
    while True:
        if j >= len(text):
            raise where.error(f"unterminated substitution in {text!r}")
        if text[j] == ")":
            return _Sub((kind, args)), j + 1
        if text[j] != " " or j + 1 >= len(text) or text[j + 1] in " )":
            # (launch's grammar: one space before each argument, none before the ")")
            raise where.error(f"$({kind} ...): one space between arguments, none before "
                              f"')' (in {text!r})")
        j += 1
        quote = text[j] if text[j] in "'\"" else None
        stops = quote if quote else " '\"()"
        j += 1 if quote else 0
        parts, chars = [], []
        while j < len(text) and text[j] not in stops:
            if text[j] == "\\" and j + 1 < len(text):  # an escaped character
                chars.append(text[j + 1])
                j += 2
            elif text.startswith("$(", j):
                if chars:
                    parts.append("".join(chars))
                    chars = []
                sub, j = _parse_substitution(text, j, where)
                parts.append(sub)
            else:
                chars.append(text[j])
                j += 1
        if chars:
            parts.append("".join(chars))
        if quote:
            if j >= len(text):
                raise where.error(f"unterminated {quote}-quoted argument in {text!r}")
            j += 1
        elif j < len(text) and text[j] in "'\"(":
            raise where.error(f"$({kind} ...): quote a value that holds {text[j]!r} "
                              f"(in {text!r})")
        args.append(parts)


def _value(pieces: list, scope: Scope, where: Where) -> str:
    return "".join(p if isinstance(p, str) else _evaluate(
        p[0], [_value(a, scope, where) for a in p[1]], scope, where) for p in pieces)


_DESCRIBE = {"var": "LaunchConfig({})", "env": "EnvVar({})",
             "find-pkg-share": "FindPackageShare(pkg={})",
             "find-pkg-prefix": "FindPackagePrefix(pkg={})", "dirname": "ThisLaunchFileDir()",
             "filename": "ThisLaunchFile()"}


def _describe_piece(piece) -> str:
    if isinstance(piece, str):
        return f"'{piece}'"
    kind, args = piece
    described = [" + ".join(_describe_piece(p) for p in a) for a in args]
    if kind == "eval":
        return f"PythonExpr({described[0]}, [{described[1] if len(args) > 1 else repr('math')}])"
    if kind in _DESCRIBE:
        return _DESCRIBE[kind].format(described[0] if described else "")
    return f"{kind}({', '.join(described)})"


def command_line(text, scope: Scope, where: Where) -> list[str]:
    """A cmd / args / ros_args attribute as launch splits it: the text between
    substitutions is split as a shell would (shlex), a substitution's value is never
    split (a value with spaces stays one argument), pieces not separated by a space join."""
    args, arg = [], []
    for piece in parse_template(str(text), where):
        if not isinstance(piece, str):
            arg.append(_value([piece], scope, where))
            continue
        try:
            tokens = shlex.split(piece)
        except ValueError as exc:  # (launch: the same refusal, with a traceback)
            raise where.error(f"cannot split {text!r} into arguments: {exc}") from None
        if not tokens:  # only spaces: they separate the pieces around them
            args.append(arg)
            arg = []
            continue
        if piece[0].isspace() and arg:
            args.append(arg)
            arg = []
        arg.append(tokens[0])
        if len(tokens) > 1:
            args.append(arg)
            args.extend([t] for t in tokens[1:-1])
            arg = [tokens[-1]]
        if piece[-1].isspace():
            args.append(arg)
            arg = []
    if arg:
        args.append(arg)
    return ["".join(a) for a in args]


_ARGS = {"var": (1, 2), "if": (2, 3), "find-exec": (1, 1), "file-content": (1, 1),
         "command": (1, 2),
         "env": (1, 2), "find-pkg-share": (1, 1),
         "find-pkg-prefix": (1, 1), "eval": (1, 2), "dirname": (0, 0), "filename": (0, 0),
         "not": (1, 1), "and": (2, 2), "or": (2, 2), "equals": (2, 2), "not-equals": (2, 2),
         "anon": (1, 1), "exec-in-pkg": (2, 2), "launch_log_dir": (0, 0), "log_dir": (0, 0),
         "any": (0, 1 << 20), "all": (0, 1 << 20), "param": (1, 2)}
_ANON = random.Random(os.getpid() ^ time.time_ns())  # (seeded: one stream per launch)


def _evaluate(kind: str, args: list[str], scope: Scope, where: Where) -> str:
    if kind not in _ARGS:
        raise where.error(f"substitution $({kind} ...) is not supported by this launcher")
    low, high = _ARGS[kind]
    if not low <= len(args) <= high:
        count = f"{low}" if low == high else f"{low} or {high}"
        raise where.error(f"$({kind} ...) takes {count} argument{'s' * (high != 1)}, got "
                          f"{len(args)}: {' '.join(args)!r}")
    if kind == "var":  # (a second argument: the value when it is not set)
        if args[0] not in scope.configs:
            if len(args) == 2:
                return args[1]
            raise where.error(f"launch configuration '{args[0]}' does not exist")
        return str(scope.configs[args[0]])
    if kind == "if":  # $(if COND THEN [ELSE]): COND a truth value; no ELSE: ''
        return args[1] if _truth(args[0], where) else (args[2] if len(args) == 3 else "")
    if kind == "command":
        return _command(args[0], args[1] if len(args) == 2 else "fail", where)
    if kind == "anon":  # launch's AnonName: one name per argument for the whole launch
        key = "anon" + args[0]
        if key not in scope.configs:
            import socket
            name = (f"{args[0]}_{socket.gethostname()}_{os.getpid()}_"
                    f"{_ANON.randint(0, sys.maxsize)}")
            scope.configs[key] = name.replace(".", "_").replace("-", "_").replace(":", "_")
        return scope.configs[key]
    if kind == "exec-in-pkg":  # launch_ros' ExecutableInPackage: $(exec-in-pkg EXEC PKG)
        import shutil
        try:
            libexec = os.path.join(get_package_prefix(args[1]), "lib", args[1])
        except (PackageNotFoundError, ValueError):
            raise where.error(f"package '{args[1]}' not found") from None
        found = shutil.which(args[0], path=libexec) if os.path.isdir(libexec) else None
        if found is None:
            raise where.error(f"executable '{args[0]}' not found in package '{args[1]}' "
                              f"({libexec})")
        return found
    if kind in ("launch_log_dir", "log_dir"):
        if not scope.log_dir:
            raise where.error(f"$({kind}): this launch has no log folder")
        return scope.log_dir
    if kind == "find-exec":
        import shutil
        found = shutil.which(args[0], path=scope.env.get("PATH"))
        if found is None:
            raise where.error(f"executable '{args[0]}' not found on the PATH")
        return found
    if kind == "file-content":
        try:
            with open(args[0], encoding="utf-8") as f:
                return f.read(1 << 24)
        except FileNotFoundError:
            raise where.error(f"File not found: {args[0]}") from None
        except (OSError, UnicodeDecodeError) as exc:
            why = getattr(exc, "strerror", None) or exc
            raise where.error(f"$(file-content {args[0]}): {why}") from None
    if kind == "env":
        if args[0] in scope.env:
            return scope.env[args[0]]
        if len(args) == 2:
            return args[1]
        raise where.error(f"environment variable '{args[0]}' does not exist")
    if kind in ("find-pkg-share", "find-pkg-prefix"):
        try:
            return (get_package_share_directory if kind == "find-pkg-share"
                    else get_package_prefix)(args[0])
        except (PackageNotFoundError, ValueError):
            raise where.error(f"package '{args[0]}' not found") from None
    if kind == "eval":
        import importlib
        # as launch's PythonExpression: the modules (default: math) by name, and math's
        # own names without it
        names = {}
        for module in (args[1].split(",") if len(args) == 2 else ["math"]):
            if module.strip():
                names[module.strip()] = importlib.import_module(module.strip())
        if "math" in names:
            names.update(vars(names["math"]))
        try:
            return str(eval(args[0], {}, names))  # noqa: S307
        except Exception as exc:
            raise where.error(f"$(eval {args[0]!r}) failed: {exc}") from None
    if kind == "dirname":
        return os.path.dirname(os.path.abspath(where.path))
    if kind == "filename":
        return os.path.basename(where.path)
    if kind in ("equals", "not-equals"):
        return str(_equal(*args) == (kind == "equals")).lower()
    if kind in ("any", "all"):  # (recorded: tests/data/launch/substitutions.json)
        raise where.error(f"$({kind} ...) fails in Jazzy's launch 3.4 whatever its arguments "
                          "(its frontend passes them by a keyword the substitution does not "
                          "take); use $(and)/$(or) or $(eval)")
    if kind == "param":  # launch_ros' Parameter: the first set_parameter of that name before
        given = iter(scope.params)
        for flag in given:
            value = next(given)
            if flag == "-p" and value.partition(":=")[0] == args[0]:
                return value.partition(":=")[2]
        if len(args) == 2:
            return args[1]
        raise where.error(f"parameter '{args[0]}' not found (set_parameter sets one)")
    if kind in ("not", "and", "or"):
        values = [_truth(v, where) for v in args]
        if kind == "not":
            return str(not values[0]).lower()
        return str(all(values) if kind == "and" else any(values)).lower()
    raise where.error(f"substitution $({kind} ...) is not supported by this launcher")


COMMAND_TIMEOUT = 60.0  # s a $(command) may take (launch waits for ever)


def _command(text: str, on_stderr: str, where: Where) -> str:
    """launch's $(command CMD [on_stderr]): CMD split as a shell would (no shell), run in
    the launcher's environment; its standard output. Its stderr: fail (the default: the
    launch ends), warn (a warning, the output used), ignore, capture (stderr is part of the
    output); a non-zero exit fails. Ours stops a command after COMMAND_TIMEOUT s."""
    if on_stderr not in ("fail", "ignore", "warn", "capture"):
        raise where.error("expected 'on_stderr' to be one of: 'fail', 'ignore', 'warn' or "
                          "'capture'")
    try:
        argv = shlex.split(text)
        done = subprocess.run(argv, stdout=subprocess.PIPE, text=True, timeout=COMMAND_TIMEOUT,
                              stderr=subprocess.STDOUT if on_stderr == "capture"
                              else subprocess.PIPE, stdin=subprocess.DEVNULL)
    except ValueError as exc:
        raise where.error(f"$(command {text!r}): cannot split it: {exc}") from None
    except FileNotFoundError as exc:
        raise where.error(f"$(command {text!r}): file not found: {exc}") from None
    except subprocess.TimeoutExpired:
        raise where.error(f"$(command {text!r}) did not end within {COMMAND_TIMEOUT:g} s") \
            from None
    except OSError as exc:
        raise where.error(f"$(command {text!r}): {exc.strerror or exc}") from None
    if done.returncode != 0:
        err = f"; its stderr: {' '.join(done.stderr.split())}" if done.stderr else ""
        raise where.error(f"executed command failed. Command: {text}{err}")
    if done.stderr and on_stderr == "fail":
        raise where.error(f"executed command showed stderr output. Command: {text}; its "
                          f"stderr: {' '.join(done.stderr.split())}")
    if done.stderr and on_stderr == "warn":
        print(f"[WARNING] [launch]: executed command showed stderr output. Command: {text}\n"
              f"Captured stderr output:\n{done.stderr}", file=sys.stderr, flush=True)
    return done.stdout


def _equal(left: str, right: str) -> bool:
    """launch's $(equals a b): two condition values compare as truth values, two numbers
    as floats (math.isclose), anything else as text."""
    truths = ("true", "1", "false", "0")
    if left.lower() in truths and right.lower() in truths:
        return (left.lower() in ("true", "1")) == (right.lower() in ("true", "1"))
    try:
        return math.isclose(float(left), float(right))
    except ValueError:
        return left == right


def _bool_attr(value, scope: Scope, where: Where) -> bool:
    """A bool attribute as launch takes it: a YAML bool, or text (substituted) that is a
    condition value."""
    return _truth(substitute(value, scope, where), where) if isinstance(value, str) \
        else bool(value)


def _truth(text: str, where: Where) -> bool:
    """launch's condition values: true/1 or false/0 (any case), nothing else."""
    value = str(text).strip().lower()
    if value in ("true", "1"):
        return True
    if value in ("false", "0"):
        return False
    raise where.error(f"condition value {text!r} is not one of true, false, 1, 0")


def _yaml_value(text: str):
    """A substituted string back to its YAML type, as launch does for parameters."""
    if text == "":
        return ""
    try:
        return yaml.safe_load(text) if isinstance(text, str) else text
    except yaml.YAMLError:
        return text


def _ros_value(value) -> str:
    """A parameter value as the node's rcl reads it from launch_ros: launch_ros writes
    the value with PyYAML into a params file, rcl's YAML parser reads it. So a text is
    plain where PyYAML leaves it plain and rcl types it (the text '1e-3', which PyYAML
    does not take for a number, reaches the node as the double 0.001, as upstream), and
    quoted where PyYAML would read it as another type ('100', 'true' stay texts)."""
    text = yaml.safe_dump(value, default_flow_style=True, width=float("inf"),
                          allow_unicode=True).strip()
    return text.removesuffix("...").strip()


# The YAML frontend's vocabulary this launcher implements, by entity: its attributes.
# Anything else is refused with its key and line (never silently ignored).
COMMON = {"if", "unless", "__line__", "__xml__"}  # (__xml__: read from an XML file)
# what becomes of a process when it ends (launch's ExecuteProcess attributes)
LIFECYCLE = {"respawn", "respawn_delay", "respawn_max_retries", "on_exit", "sigterm_timeout",
             "sigkill_timeout", "emulate_tty"}
ENTITIES = {
    "arg": {"name", "default", "description", "choice"},
    "let": {"name", "value"},
    "group": {"scoped", "forwarding", "keep", "children"},
    "timer": {"period", "children"}, "ros_timer": {"period", "children"},
    "push-ros-namespace": {"namespace"}, "push_ros_namespace": {"namespace"},
    "include": {"file", "arg"},
    "node": {"pkg", "exec", "exec_name", "name", "namespace", "output", "args", "ros_args",
             "param", "remap", "env", "launch-prefix", *LIFECYCLE},
    "executable": {"cmd", "cwd", "name", "output", "env", "shell", "launch-prefix",
                   *LIFECYCLE},
    "set_env": {"name", "value"}, "unset_env": {"name"},
    "append_env": {"name", "value", "prepend", "separator"}, "reset_env": set(),
    "set_parameter": {"name", "value"}, "set_remap": {"from", "to"},
    "set_parameters_from_file": {"filename"},
    "log": {"message"}, "shutdown": {"reason"}, "reset": {"keep"},
    "set_ros_log_dir": {"new_log_dir"}, "set_use_sim_time": {"value"},
}
OUTPUTS = ("log", "screen", "both")
# the attributes that are lists
LISTS = {"param", "remap", "env", "arg", "children", "choice", "keep"}
SCALARS = (str, int, float, bool, type(None))
# what launch_yaml reads as text only (a number or a bool there is its TypeError)
TEXT = {"if", "unless", "name", "default", "description", "value", "namespace", "file",
        "pkg", "exec", "exec_name", "output", "cmd", "cwd", "message", "launch-prefix",
        "respawn", "on_exit", "reason", "new_log_dir"}
# (NUMBERS, from launch_xml.py, which converts XML's text to them: what launch_yaml reads
# as a number of exactly that type - an int for a float is its TypeError)


def _check(kind: str, body: dict, where: Where) -> None:
    if kind not in ENTITIES:
        raise where.error(f"entity '{kind}' is not supported by this launcher (supported: "
                          f"{', '.join(sorted(ENTITIES))})")
    if not isinstance(body, dict):
        raise where.error(f"'{kind}' needs attributes, got {body!r}")
    unknown = set(body) - ENTITIES[kind] - COMMON
    if unknown:
        raise where.error(f"'{kind}' has attribute(s) {', '.join(sorted(unknown))} this "
                          f"launcher does not support (supported: "
                          f"{', '.join(sorted(ENTITIES[kind] - {'__line__'}))}, if, unless)")
    for key, value in body.items():
        # (launch reads these as text; a list or mapping - an alias of one, too - is refused
        # before it is ever turned into text)
        if key in LISTS:
            if not isinstance(value, list):
                raise where.error(f"'{kind}' attribute '{key}' must be a list, got "
                                  f"{type(value).__name__}")
        elif key != "__line__" and not isinstance(value, SCALARS):
            raise where.error(f"'{kind}' attribute '{key}' must be a string, got a "
                              f"{type(value).__name__}")
        elif key in NUMBERS and type(value) is not NUMBERS[key]:
            wanted = "an int" if NUMBERS[key] is int else "a float"
            hint = f" (write {float(value)})" if wanted == "a float" and type(value) is int \
                else ""
            raise where.error(f"'{kind}' attribute '{key}' must be {wanted}, got "
                              f"{type(value).__name__} {value!r}{hint}")
        elif key in TEXT and not isinstance(value, str):
            # (the real launcher raises TypeError on it: a file must run under both)
            raise where.error(f"'{kind}' attribute '{key}' must be a string, got "
                              f"{type(value).__name__} {value!r} (quote it: {key}: "
                              f"'{_ros_value(value)}')")


def _flag(body: dict, key: str, where: Where) -> bool:
    """A group's scoped / forwarding as launch_yaml reads it: a YAML bool is itself, and
    text is true unless empty - so `scoped: 'false'` is true there too (said here)."""
    value = body.get(key, True)
    if isinstance(value, str) and value.strip().lower() in ("false", "0", "no", "off"):
        print(f"[WARNING] [launch]: {where.path}:{where.line}: {key}: '{value}' is text, which "
              f"launch takes as true; write {key}: false (no quotes) for false",
              file=sys.stderr, flush=True)
    return bool(value)


def _applies(body: dict, scope: Scope, where: Where) -> bool:
    if "if" in body and "unless" in body:
        raise where.error("'if' and 'unless' on the same entity")
    if "if" in body:
        return _truth(substitute(str(body["if"]), scope, where), where)
    if "unless" in body:
        return not _truth(substitute(str(body["unless"]), scope, where), where)
    return True


def collect(path: str, scope: Scope, entities: list, shown: list | None = None,
            including: tuple[str, ...] = ()) -> None:
    """Resolve a launch file into processes, in order, as `ros2 launch` would. including:
    the files that include this one (a file that includes itself is refused)."""
    real = os.path.realpath(path)
    kind = os.path.splitext(path)[1].lower()
    if kind == ".py":  # (a clear line, never "not valid YAML")
        raise CliError(f"launch: {path} is a Python launch file: this fallback reads the "
                       "YAML and XML frontends (*.launch.yaml, *.launch.xml); run it with "
                       "the real `ros2 launch` of a ROS 2 Jazzy install (ros-jazzy-launch-ros)")
    if real in including:
        chain = " -> ".join([*including[including.index(real):], real])
        raise CliError(f"launch: {path} includes itself ({chain})")
    if kind == ".xml":
        try:
            with open(path, "rb") as f:
                data = f.read(1 << 24)
        except OSError as exc:
            raise CliError(f"launch: cannot read {path}: {exc.strerror or exc}") from None
        from .launch_xml import parse
        _entities(parse(path, data), path, scope, entities, shown, (*including, real))
        return
    try:
        with open(path, "rb") as f:
            text = f.read(1 << 24).decode("utf-8")
        doc = yaml.load(text, Loader=LineLoader)  # noqa: S506 - a SafeLoader subclass
    except OSError as exc:
        raise CliError(f"launch: cannot read {path}: {exc.strerror or exc}") from None
    except (UnicodeDecodeError, ValueError):
        raise CliError(f"launch: {path} is not a text (YAML) launch file") from None
    except yaml.YAMLError as exc:
        raise CliError(f"launch: {path} is not valid YAML: {' '.join(str(exc).split())}") \
            from None
    except RecursionError:
        raise CliError(f"launch: {path}: nested too deep to read") from None
    if not isinstance(doc, dict) or "launch" not in doc:
        raise CliError(f"launch: {path} is not a YAML launch file (no 'launch' key)")
    if not isinstance(doc["launch"] or [], list):
        raise CliError(f"launch: {path}: 'launch' must be a list of entities")
    try:
        _entities(doc["launch"] or [], path, scope, entities, shown, (*including, real))
    except RecursionError:  # (a file nested thousands deep: one line, not a traceback)
        raise CliError(f"launch: {path}: entities nested too deep") from None


def _entities(items: list, path: str, scope: Scope, entities: list, shown,
              including: tuple[str, ...] = (), condition: bool = True) -> None:
    """condition False: the one item's if / unless is not looked at (--show-args)."""
    for item in items:
        where = Where(path, item.get("__line__") if isinstance(item, dict) else None)
        keys = [k for k in item if k != "__line__"] if isinstance(item, dict) else []
        if len(keys) != 1:
            raise where.error(f"an entity is a mapping with one key, got {item!r}")
        kind, body = keys[0], item[keys[0]]
        if kind in ("group", "timer", "ros_timer") and isinstance(body, list):  # its children
            body = {"children": body}
        if kind in ("reset_env", "shutdown") and body is None:  # (`- reset_env:`: nothing;
            # `- reset:` fails in launch_yaml 3.4, so it is refused here too)
            body = {}
        _check(kind, body, where)
        where = Where(path, body.get("__line__", where.line))
        if condition and shown is not None and ("if" in body or "unless" in body):
            # --show-args lists what a condition may leave out too, marked (as launch does)
            was, scope.conditional = scope.conditional, True
            try:
                _entities([item], path, scope, entities, shown, including, condition=False)
            finally:
                scope.conditional = was
            continue
        if condition and not _applies(body, scope, where):
            continue
        if kind == "arg":
            name = body["name"]
            if shown is not None and name not in [n for n, *_ in shown]:
                shown.append((name, body.get("default"), body.get("description", ""),
                              [str(c.get("value")) for c in body.get("choice") or []
                               if isinstance(c, dict)], scope.conditional))
            if name not in scope.configs:
                if "default" in body:
                    scope.configs[name] = substitute(str(body["default"]), scope, where)
                elif shown is None:
                    raise where.error(f"required argument '{name}' not given "
                                      f"(use {name}:=<value>)")
            choice = body.get("choice") or []
            if not all(isinstance(c, dict) and "value" in c for c in choice):
                raise where.error(f"argument '{name}': each 'choice' needs {{value: ...}} "
                                  "(Jazzy's form: choice: [{value: a}, {value: b}])")
            choices = [str(c["value"]) for c in choice]
            if choices and name in scope.configs and scope.configs[name] not in choices:
                print(f'[ERROR] [launch.actions.declare_launch_argument]: Argument "{name}" '
                      f'provided value "{scope.configs[name]}" is not valid. Valid options '
                      f'are: {choices}', file=sys.stderr, flush=True)  # (launch's line)
                raise where.error(f"argument '{name}' is '{scope.configs[name]}', not one of "
                                  f"{choices}")
        elif kind == "let":
            scope.configs[body["name"]] = substitute(str(body["value"]), scope, where)
        elif kind in ("set_env", "unset_env"):
            name = substitute(body["name"], scope, where)
            if kind == "set_env":
                scope.env[name] = substitute(str(body["value"]), scope, where)
            else:
                scope.env.pop(name, None)
        elif kind == "append_env":  # launch's AppendEnvironmentVariable
            name = substitute(body["name"], scope, where)
            value = substitute(str(body["value"]), scope, where)
            prepend = _bool_attr(body.get("prepend", False), scope, where)
            sep = substitute(str(body.get("separator", os.pathsep)), scope, where)
            if name in scope.env:  # (an empty value is there too: ':value')
                old = scope.env[name]
                scope.env[name] = value + sep + old if prepend else old + sep + value
            else:
                scope.env[name] = value
        elif kind == "reset":  # launch's ResetLaunchConfigurations: all of them, then `keep`
            kept = _kept(body, kind, scope, where)  # (evaluated before the clearing)
            scope.configs.clear()  # (launch_ros keeps its namespace, set_parameter and
            scope.configs.update(kept)  # set_remap in them: gone too)
            scope.namespace = ""
            del scope.params[:], scope.remaps[:]
        elif kind == "reset_env":  # launch's ResetEnvironment: the launch's own again
            scope.env.clear()
            scope.env.update(scope.origin_env)
        elif kind == "set_parameters_from_file":  # launch_ros': every node after it in scope
            scope.params += ["--params-file", substitute(body["filename"], scope, where)]
        elif kind == "set_parameter":
            name = substitute(body["name"], scope, where)
            scope.params += ["-p", f"{name}:={_global_param(body['value'], scope, where)}"]
        elif kind == "set_remap":
            scope.remaps += ["-r", f"{substitute(body['from'], scope, where)}:="
                             f"{substitute(body['to'], scope, where)}"]
        elif kind in ("push-ros-namespace", "push_ros_namespace"):
            given = substitute(str(body["namespace"]), scope, where)
            ns = given.strip("/")
            scope.namespace = ns if given.startswith("/") else (
                f"{scope.namespace}/{ns}".strip("/") if ns else scope.namespace)
        elif kind == "group":
            forwarding = _flag(body, "forwarding", where)
            inner = scope.child(forwarding) if _flag(body, "scoped", where) else scope
            inner.configs.update(_kept(body, kind, scope, where))  # (evaluated outside)
            _entities(body.get("children") or [], path, inner, entities, shown, including)
        elif kind == "set_ros_log_dir":  # launch_ros': ROS_LOG_DIR from here on (in scope)
            scope.env["ROS_LOG_DIR"] = os.path.join(
                ros_log_dir(scope.env), substitute(str(body["new_log_dir"]), scope, where))
        elif kind == "set_use_sim_time":  # launch_ros': the clock of the ros_timers after it
            raise where.error("set_use_sim_time from a launch file fails in Jazzy's launch_ros "
                              "0.26, whatever its value (it gives the parameter the text, not a "
                              "bool); ros_timer counts wall time")
        elif kind in ("timer", "ros_timer"):
            if "period" not in body:
                raise where.error(f"'{kind}' needs 'period' (seconds)")
            period = substitute(str(body["period"]), scope, where)
            try:
                seconds = float(period)
            except ValueError:
                raise where.error(f"timer period {period!r} is not a number") from None
            if not 0 <= seconds < 1e9:
                raise where.error(f"timer period {seconds} must be >= 0 s")
            # (not scoped: its children act in the same configurations, later)
            inner = Scope(scope.configs, scope.env, scope.namespace, scope.delay + seconds,
                          scope.params, scope.remaps, scope.origin_env, scope.log_dir,
                          scope.conditional)
            _entities(body.get("children") or [], path, inner, entities, shown, including)
        elif kind == "include":
            # (not scoped, as in launch: what the included file declares stays visible)
            for a in body.get("arg", []):
                scope.configs[a["name"]] = substitute(str(a["value"]), scope, where)
            collect(substitute(body["file"], scope, where), scope, entities, shown, including)
        elif kind == "shutdown":  # (launch's Shutdown: the launch ends, as after Ctrl-C)
            if shown is None:
                entities.append({"shutdown": substitute(str(body.get(
                    "reason", "reason not given")), scope, where), "delay": scope.delay})
        elif kind == "log":  # (launch's LogInfo: a line from the logger launch.user)
            if shown is None:
                entities.append({"log": substitute(body["message"], scope, where),
                                 "delay": scope.delay})
        elif shown is None:
            entities.append({**(_node(body, scope, where) if kind == "node"
                                else _executable(body, scope, where)), "delay": scope.delay})


def _kept(body: dict, kind: str, scope: Scope, where: Where) -> dict:
    """The `keep` list of a group or a reset, substituted in `scope`: name -> value."""
    out = {}
    for kept in body.get("keep", []):
        if not isinstance(kept, dict) or set(kept) - COMMON != {"name", "value"}:
            raise where.error(f"each 'keep' of a {kind} is {{name: ..., value: ...}}")
        out[substitute(str(kept["name"]), scope, where)] = substitute(
            str(kept["value"]), scope, where)
    return out


def _global_param(raw: str, scope: Scope, where: Where) -> str:
    """set_parameter's value as launch_ros passes it: the text read as YAML, then given to
    the node as Python writes that value (`'12'` reaches it as the integer 12, `True` as
    a bool). A list would reach it as the text '(1, 2)', nothing as a broken argument:
    both refused."""
    text = substitute(raw, scope, where)
    value = _yaml_value(text)
    if isinstance(value, list):
        raise where.error(f"set_parameter value {text!r}: launch passes a list to the node "
                          f"as the text {str(tuple(value))!r}; give it as the node's param")
    if isinstance(value, dict) or value is None or value == "":
        raise where.error(f"set_parameter value {text!r} is not a parameter value (a "
                          "string, number or bool)")
    return str(value)


def _lifecycle(body: dict, scope: Scope, where: Where) -> dict:
    """respawn (text read as a bool: true/false/1/0), respawn_delay (s, >= 0),
    respawn_max_retries (< 0: for ever), on_exit (only 'shutdown': the launch ends when
    the process does), as launch's ExecuteProcess."""
    out = {"respawn": False, "respawn_delay": 0.0, "respawn_max_retries": -1,
           "shutdown_on_exit": False, "tty": False}
    if "emulate_tty" in body:  # (launch: the process's stdout and stderr are terminals)
        if not isinstance(body["emulate_tty"], bool):
            raise where.error(f"emulate_tty must be a bool (true or false), got "
                              f"{body['emulate_tty']!r}")
        out["tty"] = body["emulate_tty"]
    if "respawn" in body:
        text = substitute(body["respawn"], scope, where)
        value = _yaml_value({"1": "true", "0": "false"}.get(text, text))
        if not isinstance(value, bool):
            raise where.error(f"respawn '{text}' is not a bool (true or false)")
        out["respawn"] = value
    if "respawn_delay" in body:
        if not body["respawn_delay"] >= 0.0:
            raise where.error(f"respawn_delay {body['respawn_delay']} is negative (seconds "
                              "before the process is started again)")
        out["respawn_delay"] = float(body["respawn_delay"])
    if "respawn_max_retries" in body:
        out["respawn_max_retries"] = body["respawn_max_retries"]
    # how it is stopped: SIGINT, SIGTERM sigterm_timeout s later, SIGKILL sigkill_timeout s
    # after that; each the attribute, or the launch configuration of that name (an
    # argument `sigterm_timeout:=2`), or 5 s (launch's). The texts are launch's, for its
    # "failed to terminate '5' seconds" lines.
    texts, seconds = {}, {}
    for key in ("sigterm_timeout", "sigkill_timeout"):
        if key in body:
            if body[key] < 0.0:
                raise where.error(f"{key} {body[key]} is negative")
            texts[key] = str(body[key])
        else:
            texts[key] = scope.configs.get(key, "5")
        try:
            seconds[key] = float(texts[key])
            if not 0.0 <= seconds[key] < math.inf:
                raise ValueError
        except ValueError:
            # (launch takes .inf: the process is then stopped by nothing but a SIGKILL of
            # the launcher, which leaves it orphaned)
            raise where.error(f"{key} '{texts[key]}' is not a finite number of seconds "
                              ">= 0") from None
    kill_s = seconds["sigterm_timeout"] + seconds["sigkill_timeout"]  # (after the SIGINT)
    out["stop_after"] = (texts["sigterm_timeout"], seconds["sigterm_timeout"], str(kill_s),
                         kill_s)
    if "on_exit" in body:
        action = substitute(body["on_exit"], scope, where)
        if action != "shutdown":
            raise where.error(f"on_exit '{action}': only 'shutdown' is supported (as launch)")
        out["shutdown_on_exit"] = True
    return out


def _output(body: dict, scope: Scope, where: Where) -> str:
    """A process's `output`; OVERRIDE_LAUNCH_PROCESS_OUTPUT (what `-a` sets) replaces it."""
    forced = os.environ.get("OVERRIDE_LAUNCH_PROCESS_OUTPUT")
    if forced:
        if forced not in OUTPUTS:
            raise CliError(f"launch: OVERRIDE_LAUNCH_PROCESS_OUTPUT is '{forced}', not one "
                           f"of {', '.join(OUTPUTS)}")
        return forced
    output = substitute(str(body.get("output", "log")), scope, where)
    if output not in OUTPUTS:
        raise where.error(f"output '{output}' is not one of {', '.join(OUTPUTS)}")
    return output


def _prefixed(cmd: list[str], body: dict, scope: Scope, where: Where) -> list[str]:
    """The command after its prefix, as launch prefixes it: the entity's own
    `launch-prefix`, or else the `launch-prefix` configuration (`--launch-prefix`, or the
    argument `launch-prefix:=...`) if the executable's name matches `launch-prefix-filter`
    from its start (re.match) or there is no filter."""
    if "launch-prefix" in body:
        return command_line(body["launch-prefix"], scope, where) + cmd
    prefix = scope.configs.get("launch-prefix", "")
    wanted = scope.configs.get("launch-prefix-filter", "")
    try:
        applies = not wanted or re.match(wanted, os.path.basename(cmd[0])) is not None
    except re.error as exc:
        raise where.error(f"launch-prefix-filter {wanted!r} is not a regular expression: "
                          f"{exc}") from None
    return (command_line(prefix, scope, where) if applies else []) + cmd


def _process_env(body: dict, scope: Scope, where: Where) -> dict:
    env = dict(scope.env)
    for e in body.get("env", []):
        env[substitute(e["name"], scope, where)] = substitute(str(e["value"]), scope, where)
    return env


def _executable(body: dict, scope: Scope, where: Where) -> dict:
    cmd = _prefixed(command_line(body["cmd"], scope, where), body, scope, where)
    name = substitute(body.get("name", os.path.basename(cmd[0])), scope, where)
    return {"name": name, "cmd": cmd, "output": _output(body, scope, where),
            "env": _process_env(body, scope, where),
            "cwd": substitute(body.get("cwd"), scope, where) if body.get("cwd") else None,
            **_lifecycle(body, scope, where)}


def _param_args(params: list, scope: Scope, where: Where, prefix: str = "") -> list[str]:
    out = []
    for p in params:
        if "from" in p:
            if prefix or "name" in p:
                raise where.error("param 'from' cannot be nested or have a name")
            path = substitute(p["from"], scope, where)
            substs = _bool_attr(p.get("allow_substs", False), scope, where)
            out += ["--params-file", _substituted_file(path, scope, where) if substs else path]
            continue
        name = prefix + substitute(p["name"], scope, where)
        if "param" in p:
            out += _param_args(p["param"], scope, where, name + ".")
            continue
        if "value" not in p:
            raise where.error(f"parameter '{name}' has no value")
        raw, as_text = p["value"], bool(p.get("__xml__"))
        if as_text and "value-sep" in p:  # (XML: one text, split into the list's items)
            raw = raw.split(p["value-sep"]) if raw else []
        value = _param_value(raw, p.get("type"), scope, where, name, as_text)
        out += ["-p", f"{name}:={_ros_value(value)}"]
    return out


def _substituted_file(path: str, scope: Scope, where: Where) -> str:
    """`from: FILE` with `allow_substs: true` (launch_ros' ParameterFile): the file's text
    with its $(...) substituted, written to a file of its own that the node reads (rcl
    then types `$(var x)` = 42 as the integer it reads)."""
    import tempfile
    try:
        with open(path, encoding="utf-8") as f:
            text = f.read(1 << 24)
    except (OSError, UnicodeDecodeError) as exc:
        raise where.error(f"parameter file {path}: {getattr(exc, 'strerror', None) or exc}") \
            from None
    fd, out = tempfile.mkstemp(prefix="launch_params_", suffix=".yaml")
    with os.fdopen(fd, "w", encoding="utf-8") as f:
        f.write(substitute(text, scope, Where(path, None)))
    return out


SCALAR_TYPES = {"str": str, "int": int, "float": float, "bool": bool}
PARAM_TYPES = (*SCALAR_TYPES, *(f"list_of_{t}" for t in SCALAR_TYPES), "yaml")


def _has_substitution(text, where: Where) -> bool:
    return isinstance(text, str) and any(
        not isinstance(piece, str) for piece in parse_template(text, where))


def _param_value(raw, kind: str | None, scope: Scope, where: Where, name: str,
                 as_text: bool = False):
    """A parameter's value as launch_ros' YAML frontend makes it (measured against it:
    tests/data/launch/node_cases.json). The value keeps its YAML type - a quoted '100'
    is a string - and `type` must then be that type exactly; only text that holds a
    substitution is read after substituting, as YAML (or as `type` says). as_text (XML,
    where every value is text): every value is read so."""
    def refuse(why: str):
        return where.error(f"parameter '{name}': {why}")
    if kind is not None and kind not in PARAM_TYPES:
        raise refuse(f"type {kind!r} is not one of {', '.join(PARAM_TYPES)}")
    if isinstance(raw, list):
        if kind is not None and not kind.startswith("list_of_") and kind != "yaml":
            raise refuse(f"a list where type {kind} takes one value")
        if not raw:
            raise refuse("an empty list (a parameter's type cannot be told from it)")
        item_kind = kind[8:] if kind and kind.startswith("list_of_") else None
        return _one_type([_scalar_param(v, item_kind, scope, where, refuse, as_text)
                          for v in raw], raw, refuse)
    if kind is not None and kind.startswith("list_of_"):
        raise refuse(f"type {kind} takes a YAML list, got {raw!r}")
    value = _scalar_param(raw, None if kind == "yaml" else kind, scope, where, refuse,
                          as_text)
    return _one_type(value, value, refuse) if isinstance(value, list) else value


def _one_type(values: list, shown, refuse) -> list:
    """A parameter list has one type ([1, 2.5] and [a, 1] are refused, as upstream)."""
    if len({type(v) for v in values}) > 1:
        raise refuse(f"the list {shown!r} mixes types (a parameter list has one type)")
    return values


def _scalar_param(raw, kind: str | None, scope: Scope, where: Where, refuse,
                  as_text: bool = False):
    if (as_text and isinstance(raw, str)) or _has_substitution(raw, where):
        text = substitute(raw, scope, where)
        if kind == "str":
            return text
        value = _yaml_value(text)
        if kind is None:
            if isinstance(value, list) and all(isinstance(v, SCALARS) for v in value):
                return value
            if isinstance(value, (dict, list)) or value is None:
                raise refuse(f"{text!r} read as YAML is a {type(value).__name__}, not a "
                             "parameter value")
            return value
        if kind == "float" and type(value) is int:
            return float(value)
        if type(value) is not SCALAR_TYPES[kind]:
            raise refuse(f"{text!r} is not of type {kind}")
        return value
    if raw is None or isinstance(raw, dict):
        raise refuse(f"{raw!r} is not a parameter value (a string, number, bool or a list "
                     "of one of them)")
    if kind is not None and type(raw) is not SCALAR_TYPES[kind]:
        raise refuse(f"{raw!r} is a {type(raw).__name__}, type says {kind} (launch does not "
                     "convert a value written without a substitution)")
    return raw


def _node(body: dict, scope: Scope, where: Where) -> dict:
    if "exec" not in body:
        raise where.error("'node' needs 'exec'")
    exe = substitute(body["exec"], scope, where)
    if "pkg" in body:
        pkg = substitute(body["pkg"], scope, where)
        try:
            path = os.path.join(get_package_prefix(pkg), "lib", pkg, exe)
        except (PackageNotFoundError, ValueError):
            raise where.error(f"package '{pkg}' not found") from None
        if not os.access(path, os.X_OK):
            raise where.error(f"executable '{exe}' not found in package '{pkg}'")
    else:  # no package: a path, or a program on PATH (as launch_ros runs it)
        import shutil
        path = exe if os.sep in exe else shutil.which(exe)
        if not path or not os.access(path, os.X_OK):
            raise where.error(f"executable '{exe}' not found (no 'pkg': a path or a "
                              "program on PATH)")
        exe = os.path.basename(path)
    cmd = [path, *command_line(body.get("args", ""), scope, where), "--ros-args"]
    # ros_args first, as launch_ros puts them: rcl takes the first of two rules for one name,
    # so `ros_args: "-r __node:=x"` wins over `name` (it was appended last, and lost)
    cmd += command_line(body.get("ros_args", ""), scope, where)
    if "name" in body:
        cmd += ["-r", f"__node:={substitute(body['name'], scope, where)}"]
    cmd = _prefixed(cmd, body, scope, where)
    # the output's label: exec_name, or the program (the prefix's if any), not the node name
    label = substitute(body["exec_name"], scope, where) if "exec_name" in body else \
        os.path.basename(cmd[0])
    ns = substitute(str(body.get("namespace", "")), scope, where).strip("/")
    full_ns = "/".join(x for x in (scope.namespace, ns) if x) if not str(
        body.get("namespace", "")).startswith("/") else ns
    if full_ns:
        cmd += ["-r", f"__ns:=/{full_ns}"]
    # (set_parameter's and set_remap's first, as launch_ros: a node's own parameter
    # replaces one of set_parameter, and of two remaps of one name the first applies)
    cmd += scope.params + _param_args(body.get("param", []), scope, where) + scope.remaps
    for r in body.get("remap", []):
        cmd += ["-r", f"{substitute(r['from'], scope, where)}:={substitute(r['to'], scope, where)}"]
    return {"name": label, "cmd": cmd, "output": _output(body, scope, where),
            "env": _process_env(body, scope, where), "cwd": None,
            **_lifecycle(body, scope, where)}


_SCREEN_LOCK = threading.Lock()


def say(line: str) -> None:
    """One whole line on the screen: the launcher's own lines and every process's output
    come from several threads (print() writes a text and its newline apart, and another
    thread's line came between them)."""
    if not line.endswith("\n"):
        line += "\n"
    with _SCREEN_LOCK:
        try:
            sys.stdout.write(line)
            sys.stdout.flush()
        except BrokenPipeError:  # the screen's reader has gone (`| head`): the launch goes
            # on, its log file gets every line still (as launch's)
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
            os.close(devnull)


def ros_log_dir(env) -> str:
    """ROS' log folder in an environment: $ROS_LOG_DIR, else $ROS_HOME/log (~/.ros/log)."""
    return env.get("ROS_LOG_DIR") or os.path.join(
        env.get("ROS_HOME", os.path.expanduser("~/.ros")), "log")


def log_folder() -> str:
    """The folder a launch started now logs to: ros_log_dir(), then the time, the host and
    the pid, as launch names it."""
    import socket
    return os.path.join(ros_log_dir(os.environ), time.strftime("%Y-%m-%d-%H-%M-%S-") +
                        f"{time.time_ns() % 10**6:06d}-{socket.gethostname()}-{os.getpid()}")


class LaunchLog:
    """The launch log file, where launch puts it ($ROS_LOG_DIR or ~/.ros/log, a folder per
    launch, `latest` a link to the newest): every line of the launcher and what the
    processes' `output` sends to the log, each line whole and after the time it was written
    (`1797923842.0628109 [talk-1] hi`), as the running launch 3.4.3 writes it."""

    def __init__(self, folder: str) -> None:
        self.folder = folder
        base = os.path.dirname(folder)
        try:
            os.makedirs(self.folder, exist_ok=True)
        except OSError as exc:
            raise CliError(f"launch: cannot make the launch log folder {self.folder}: "
                           f"{exc.strerror} (ROS_LOG_DIR chooses where it goes)") from None
        latest = os.path.join(base, "latest")  # launch's link to the newest folder
        try:
            if os.path.islink(latest):  # (anything else of that name is left alone)
                os.unlink(latest)
            if not os.path.lexists(latest):
                os.symlink(self.folder, latest, target_is_directory=True)
        except OSError:  # another launch renewed it at the same moment
            pass
        self._file = open(os.path.join(self.folder, "launch.log"), "a")  # noqa: SIM115
        self._lock = threading.Lock()

    def write(self, line: str) -> None:
        with self._lock:
            if self._file.closed:
                return
            self._file.write(f"{time.time():.7f} {line.rstrip(chr(10))}\n")
            self._file.flush()

    def say(self, line: str) -> None:
        """A line of the launcher: on the screen and in the log."""
        say(line)
        self.write(line)

    def close(self) -> None:
        with self._lock:
            self._file.close()


def _pump(stream, label: str, screen: bool, log: LaunchLog | None) -> None:
    """One output stream of a process: to the screen (prefixed with its name) and/or the
    launch log file, as `output` says (launch's log: stdout to the log, stderr to both)."""
    while True:
        try:
            line = stream.readline()
        except OSError:  # (a terminal's reading end: EIO once the process has ended)
            break
        if not line:
            break
        if line.endswith(b"\r\n"):  # (a terminal writes \r\n: emulate_tty)
            line = line[:-2] + b"\n"
        text = f"[{label}] {line.decode(errors='replace')}"
        if screen:
            say(text)
        if log is not None:
            log.write(text)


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
    if args.launch_prefix_filter is not None and args.launch_prefix is None:
        raise CliError("--launch-prefix must be specified if --launch-prefix-filter is "
                       "provided")
    if args.show_all_subprocesses_output:
        os.environ["OVERRIDE_LAUNCH_PROCESS_OUTPUT"] = "both"
    cli_args = {}
    for item in rest:
        # (ros2launch's rule: a ':=', not first, and not last unless there is another one;
        # 'empty:=' is malformed, 'a:=b:=' gives a the value 'b:=')
        count = item.count(":=")
        if not count or item.startswith(":=") or (count == 1 and item.endswith(":=")):
            raise CliError(f"launch: malformed launch argument '{item}', expected format "
                           "'<name>:=<value>'")
        k, v = item.split(":=", 1)
        cli_args[k] = v
    if args.launch_prefix is not None:  # (ros2launch: as the last launch arguments)
        cli_args["launch-prefix"] = args.launch_prefix
    if args.launch_prefix_filter is not None:
        cli_args["launch-prefix-filter"] = args.launch_prefix_filter
    entities: list = []
    if args.show_args:
        shown: list = []
        collect(path, Scope(dict(cli_args), dict(os.environ), log_dir=log_folder()), entities,
                shown)
        print("Arguments (pass arguments as '<name>:=<value>'):")
        for name, default, desc, choices, conditional in shown:  # each once, as launch
            desc = desc or "no description given"
            if choices:
                desc += f". Valid choices are: {choices}"
            print(f"\n    '{name}':{'*' if conditional else ''}\n        {desc}")
            if default is not None:  # (a required one: no line)
                print(f"        (default: {describe(default, Where(path, None))})")
        if any(conditional for *_, conditional in shown):
            print("\n* argument(s) which are only used if specific conditions occur")
        return 0
    if args.print:  # (launch prints its description objects; this, what they resolve to)
        collect(path, Scope(dict(cli_args), dict(os.environ), log_dir=log_folder()), entities)
        print(f"<launch description of {path}>")
        for i, ent in enumerate(entities):
            branch = "└── " if i == len(entities) - 1 else "├── "
            if "log" in ent:
                print(f"{branch}LogInfo(msg={ent['log']!r})")
                continue
            if "shutdown" in ent:
                print(f"{branch}Shutdown(reason={ent['shutdown']!r})")
                continue
            extra = "".join(f", {k}={ent[k]!r}" for k in ("delay", "respawn")
                            if ent.get(k)) + (", on_exit='shutdown'"
                                              if ent.get("shutdown_on_exit") else "")
            print(f"{branch}ExecuteProcess(name={ent['name']!r}, cmd={ent['cmd']!r}, "
                  f"cwd={ent['cwd']!r}, output={ent['output']!r}{extra})")
        return 0
    log = LaunchLog(log_folder())
    header = [f"[INFO] [launch]: All log files can be found below {log.folder}",
              "[INFO] [launch]: Default logging verbosity is set to "
              f"{'DEBUG' if args.debug else 'INFO'}"]
    try:
        collect(path, Scope(dict(cli_args), dict(os.environ), log_dir=log.folder), entities)
    except CliError as exc:  # one line on the screen; the log says it too, as launch's
        for line in header:
            log.write(line)
        log.write(f"[ERROR] [launch]: {str(exc).removeprefix('launch: ')}")
        log.close()
        raise
    for line in header:
        log.say(line)
    return supervise(entities, log, debug=args.debug)


def supervise(entities: list[dict], log: LaunchLog, debug: bool = False) -> int:
    """Start every process, say so as launch does, report each end when it happens; a
    stop signal ends them all (SIGINT, then SIGTERM, then SIGKILL)."""
    stop = StopFlag()
    received = stop.signals
    # Ctrl-C, a service manager's SIGTERM and a closed terminal's SIGHUP all stop the launch
    on_stop(stop)
    procs = []
    started = time.monotonic()
    waiting = sorted(entities, key=lambda e: e.get("delay", 0.0))  # (stable: file order)
    numbered = 0  # processes, those that could not start too (launch numbers them all)
    code = 0
    respawns: list[tuple[float, dict, str]] = []  # (when, entity, its label): to start again
    retries: dict[str, int] = {}

    def start(ent: dict, label: str | None = None) -> None:
        nonlocal numbered, code
        if "log" in ent:
            log.say(f"[INFO] [launch.user]: {ent['log']}")
            return
        if "shutdown" in ent:  # (launch says nothing of its reason)
            stop.set()
            return
        if label is None:  # (a respawned process keeps its label, as launch's)
            numbered += 1
            label = f"{ent['name']}-{numbered}"
        if debug:
            changed = {k: v for k, v in ent["env"].items() if os.environ.get(k) != v}
            gone = sorted(set(os.environ) - set(ent["env"]))
            log.say(f"[DEBUG] [{label}]: cmd {ent['cmd']!r}, cwd {ent['cwd']!r}, env set "
                    f"{changed!r}, env unset {gone!r}")
        ends = [os.openpty() for _ in range(2)] if ent.get("tty") else None
        try:
            p = subprocess.Popen(ent["cmd"], stdout=ends[0][1] if ends else subprocess.PIPE,
                                 stderr=ends[1][1] if ends else subprocess.PIPE,
                                 start_new_session=True, preexec_fn=dies_with_me(),
                                 env={**ent["env"], "PYTHONUNBUFFERED": "1"}, cwd=ent["cwd"])
            if ends:  # (emulate_tty: the process writes to terminals, read here)
                p.stdout, p.stderr = (os.fdopen(master, "rb") for master, _ in ends)
                for _, slave in ends:
                    os.close(slave)
        except OSError as exc:  # not there, not executable, a bad cwd: the rest runs on
            for master, slave in ends or ():
                os.close(master)
                os.close(slave)
            code = 1  # (launch's own line, and its reason without launch's traceback)
            log.say(f"[ERROR] [{label}]: exception occurred while executing process:\n"
                    f"{type(exc).__name__}: {exc}")
            return
        log.say(f"[INFO] [{label}]: process started with pid [{p.pid}]")
        out_log = log if ent["output"] != "screen" else None
        mine = []
        for stream, screen in ((p.stdout, ent["output"] != "log"), (p.stderr, True)):
            pump = threading.Thread(target=_pump, args=(stream, label, screen, out_log),
                                    daemon=True)
            pump.start()
            mine.append(pump)
        procs.append((label, p, mine, ent))

    def start_due() -> None:
        while waiting and time.monotonic() - started >= waiting[0].get("delay", 0.0):
            start(waiting.pop(0))
        for item in [r for r in respawns if r[0] <= time.monotonic()]:
            respawns.remove(item)
            start(item[1], item[2])

    def after_end(label: str, ent: dict) -> None:
        """on_exit shutdown ends the launch; respawn starts the process again."""
        if stop.is_set():
            return
        if ent.get("shutdown_on_exit"):
            log.say(f"[INFO] [launch]: process[{label}] was required: shutting down "
                    "launched system")
            stop.set()
        elif ent.get("respawn") and (ent["respawn_max_retries"] < 0
                                     or retries.get(label, 0) < ent["respawn_max_retries"]):
            retries[label] = retries.get(label, 0) + 1
            respawns.append((time.monotonic() + ent["respawn_delay"], ent, label))
    start_due()

    def report_ended() -> None:
        nonlocal code
        for item in list(procs):  # (an ended one leaves the list: a process respawned for
            label, p, mine, ent = item  # hours does not grow it)
            if p.poll() is None:
                continue
            procs.remove(item)
            for pump in mine:  # a process's last lines are printed before its end is
                pump.join(timeout=2.0)
            rc = p.returncode
            if rc not in (0, -signal.SIGINT):
                code = 1
            log.say(f"[INFO] [{label}]: process has finished cleanly [pid {p.pid}]" if rc == 0
                else f"[ERROR] [{label}]: process has died [pid {p.pid}, exit code {rc}, "
                f"cmd '{' '.join(p.args)}'].")
            after_end(label, ent)

    while not stop.is_set() and (waiting or respawns or procs):  # (procs: not yet reported)
        report_ended()
        stop.wait(0.05)
        start_due()
    if received and received[0]:  # (0: stop.set(), an on_exit shutdown, said already)
        name = {signal.SIGINT: "user interrupted with ctrl-c (SIGINT)"}.get(
            received[0], f"signal {signal.Signals(received[0]).name} received")
        log.say(f"[WARNING] [launch]: {name}")
    # launch's escalation, with its lines: SIGINT to each (newest first), SIGTERM
    # sigterm_timeout s later, SIGKILL sigterm_timeout + sigkill_timeout s after the SIGINT
    report_ended()
    stopping = [[label, p, ent["stop_after"], 0] for label, p, _, ent in reversed(procs)
                if p.poll() is None]  # (label, process, timeouts, signals sent so far)
    since = time.monotonic()
    while stopping:
        waited = time.monotonic() - since
        for item in stopping:
            label, p, (term_text, term_s, kill_text, kill_s), _ = item
            while item[3] < 3 and waited >= (0.0, term_s, kill_s)[item[3]] \
                    and p.poll() is None:
                sig = (signal.SIGINT, signal.SIGTERM, signal.SIGKILL)[item[3]]
                if item[3]:
                    log.say(f"[ERROR] [{label}]: process[{label}] failed to terminate '"
                            f"{(term_text, kill_text)[item[3] - 1]}' seconds after receiving "
                            f"'{('SIGINT', 'SIGTERM')[item[3] - 1]}', escalating to "
                            f"'{signal.Signals(sig).name}'")
                log.say(f"[INFO] [{label}]: sending signal '{signal.Signals(sig).name}' to "
                        f"process[{label}]")
                item[3] += 1
                try:
                    os.killpg(p.pid, sig)
                except ProcessLookupError:
                    pass
        time.sleep(0.05)
        report_ended()
        stopping = [item for item in stopping if item[1].poll() is None]
    for _, p, _, _ in procs:
        p.wait()
    report_ended()
    log.close()
    return code
