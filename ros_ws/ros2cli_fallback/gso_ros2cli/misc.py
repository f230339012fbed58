"""ros2 node list|info, ros2 service list|type|find|call, ros2 interface show|list|proto|package,
ros2 pkg"""

from __future__ import annotations

import math
import os
import sys
import time

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from .common import (
    CliError,
    CliNode,
    absolute_name,
    add_strategy_args,
    fill,
    get_interface,
    hidden,
    to_yaml,
)


def add_parsers(sub):
    p = sub.add_parser("node", help="Various node related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    add_strategy_args(v)
    v.add_argument("-a", "--all", action="store_true", help="Display all nodes even hidden ones")
    v.add_argument("-c", "--count-nodes", action="store_true",
                   help="Only display the number of nodes discovered")
    v = verbs.add_parser("info")
    v.add_argument("node_name", help="the node's full name (with its namespace: /name)")
    v.add_argument("--include-hidden", action="store_true",
                   help="Display hidden topics, services, and actions as well")
    add_strategy_args(v)
    p.set_defaults(func=node_main)
    p = sub.add_parser("service", help="Various service related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    v.add_argument("-t", "--show-types", action="store_true")
    v.add_argument("-c", "--count-services", action="store_true",
                   help="Only display the number of services discovered")
    v.add_argument("--include-hidden-services", action="store_true",
                   help="Consider hidden services as well")
    add_strategy_args(v)
    v = verbs.add_parser("type")
    v.add_argument("service_name")
    add_strategy_args(v)
    v = verbs.add_parser("find", help="Output a list of available services of a given type")
    v.add_argument("service_type")
    v.add_argument("-c", "--count-services", action="store_true",
                   help="Only display the number of services discovered")
    v.add_argument("--include-hidden-services", action="store_true",
                   help="Consider hidden services as well")
    add_strategy_args(v)
    v = verbs.add_parser("info", help="Print information about a service")
    v.add_argument("service_name", help="Name of the ROS service to get info (e.g. "
                   "'/add_two_ints')")
    v.add_argument("--include-hidden-services", action="store_true",
                   help="Consider hidden services as well")
    add_strategy_args(v)
    v = verbs.add_parser("call")
    v.add_argument("service_name")
    v.add_argument("service_type")
    v.add_argument("values", nargs="?", default="{}")
    v.add_argument("--stdin", action="store_true", help="Read values from standard input")
    v.add_argument("-r", "--rate", metavar="N", type=float,
                   help="Repeat the call at a specific rate in Hz")
    p.set_defaults(func=service_main)
    p = sub.add_parser("interface", help="Show information about ROS interfaces")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("show")
    v.add_argument("type", help="an interface (e.g. std_msgs/msg/String); '-' reads it from "
                   "stdin")
    comments = v.add_mutually_exclusive_group()
    comments.add_argument("--all-comments", action="store_true",
                          help="Show all comments, including for nested interface definitions")
    comments.add_argument("--no-comments", action="store_true",
                          help="Show no comments or whitespace")
    v = verbs.add_parser("list")
    for flag, name in (("-m", "--only-msgs"), ("-s", "--only-srvs"), ("-a", "--only-actions")):
        v.add_argument(flag, name, action="store_true")
    v = verbs.add_parser("proto", help="Output an interface prototype")
    v.add_argument("type", help="an interface (e.g. std_msgs/msg/String)")
    v.add_argument("--no-quotes", action="store_true", help="if true output has no outer "
                   "quotes.")
    v = verbs.add_parser("package")
    v.add_argument("package_name")
    for flag, name in (("-m", "--only-msgs"), ("-s", "--only-srvs"), ("-a", "--only-actions")):
        v.add_argument(flag, name, action="store_true")
    v = verbs.add_parser("packages", help="Output a list of packages that provide interfaces")
    for flag, name in (("-m", "--only-msgs"), ("-s", "--only-srvs"), ("-a", "--only-actions")):
        v.add_argument(flag, name, action="store_true")
    p.set_defaults(func=interface_main)
    p = sub.add_parser("pkg", help="Various package related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("list")
    v = verbs.add_parser("executables")
    v.add_argument("package_name", nargs="?")
    v.add_argument("--full-path", action="store_true")
    verbs.add_parser("prefix").add_argument("package_name")
    v = verbs.add_parser("xml", help="Output the XML of the package manifest or a specific "
                         "tag")
    v.add_argument("package_name", help="The package name")
    v.add_argument("-t", "--tag", help="The XML tag to output (e.g. 'version')")
    p.set_defaults(func=pkg_main)


def _split(full: str) -> tuple[str, str]:
    ns, _, name = full.rpartition("/")
    return name, ns or "/"


def node_main(args) -> int:
    with CliNode(args=args) as cli:
        cli.discover(own=args.verb != "list")
        if args.verb == "list":
            names = cli.node_names(unique=False, hidden=args.all)
            if args.count_nodes:
                print(len(names))
            elif names:
                if len(set(names)) != len(names):  # (as ros2node warns, on stderr)
                    print("WARNING: Be aware that there are nodes in the graph that share an "
                          "exact name, which can have unintended side effects.",
                          file=sys.stderr)
                print(*names, sep="\n")
            return 0
        full = args.node_name  # (as ros2node: the full name, 'name' alone is not found)
        if not full.startswith("/") or not cli.wait_for_node(full):
            raise CliError(f"Unable to find node '{args.node_name}'")
        name, ns = _split(full)
        n = cli.node
        sections = [
            ("Subscribers", n.get_subscriber_names_and_types_by_node(name, ns)),
            ("Publishers", n.get_publisher_names_and_types_by_node(name, ns)),
            ("Service Servers", n.get_service_names_and_types_by_node(name, ns)),
            ("Service Clients", n.get_client_names_and_types_by_node(name, ns)),
            ("Action Servers", []), ("Action Clients", [])]
        print(full)
        for title, items in sections:  # (ros2node: an empty section is an empty line)
            print(f"  {title}:")
            shown = [(t, types) for t, types in sorted(items)
                     if args.include_hidden or not hidden(t)]
            for topic, types in shown:
                print(f"    {topic}: {', '.join(types)}")
            if not shown:
                print()
        return 0


def service_main(args) -> int:
    with CliNode(args=args) as cli:
        cli.discover(own=args.verb in ("call", "info"))
        if args.verb == "type":
            name = args.service_name if args.service_name.startswith("/") else \
                "/" + args.service_name
            types = dict(cli.service_names_and_types()).get(name)
            if not types:
                raise CliError(f"Unknown service '{name}'")
            print("\n".join(types))
            return 0
        if args.verb == "info":  # (hidden ones are found when asked for by name)
            types = dict(cli.service_names_and_types()).get(args.service_name)
            if not types:
                raise CliError(f"Unknown service '{args.service_name}'")
            print(f"Type: {types[0] if len(types) == 1 else types}")
            print(f"Clients count: {cli.node.count_clients(args.service_name)}")
            print(f"Services count: {cli.node.count_services(args.service_name)}")
            return 0
        if args.verb in ("list", "find"):
            found = [(name, types) for name, types in sorted(cli.service_names_and_types())
                     if (args.include_hidden_services or not hidden(name)) and (
                         args.verb == "list" or args.service_type in types)]
            if args.count_services:
                print(len(found))
            for name, types in [] if args.count_services else found:
                print(f"{name} [{', '.join(types)}]"
                      if getattr(args, "show_types", False) else name)
            return 0
        return _call(cli, args)


def _call(cli, args) -> int:
    """As ros2service's call: waits for the service as long as it takes (saying so once),
    calls it, once or at --rate Hz until stopped; the values from --stdin if asked."""
    if args.rate is not None and not 0 < args.rate < math.inf:
        raise CliError("rate must be greater than zero")  # (and finite)
    cls = get_interface(args.service_type, "srv")
    request = cls.Request()
    text = sys.stdin.buffer.read().decode() if args.stdin else args.values
    try:
        values = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise CliError(f"the values are not YAML: {' '.join(str(exc).split())}") from None
    fill(request, values)
    name = absolute_name(args.service_name)
    client = cli.node.create_client(cls, name)
    if not client.service_is_ready():
        print("waiting for service to become available...", flush=True)
        while not cli.spin_until(client.service_is_ready, 1.0):
            pass
    while True:
        print(f"requester: making request: {request!r}\n", flush=True)
        last = time.time()
        future = client.call_async(request)
        cli.spin_until(future.done, math.inf)
        print(f"response:\n{future.result()!r}\n", flush=True)
        if args.rate is None:
            return 0
        time.sleep(max(0.0, last + 1.0 / args.rate - time.time()))


def _interfaces(package: str) -> list[str]:
    from ament_index_python import get_resource
    content, _ = get_resource("rosidl_interfaces", package)
    names = {line.rsplit(".", 1)[0] for line in content.splitlines() if "/" in line}
    return sorted(f"{package}/{n}" for n in names)


def _kinds(args) -> list[str]:
    """The interface kinds -m / -s / -a ask for (none: every kind)."""
    return [k for k, flag in (("msg", args.only_msgs), ("srv", args.only_srvs),
                              ("action", args.only_actions)) if flag]


def interface_main(args) -> int:
    from ament_index_python import get_resources
    if args.verb == "package":
        if args.package_name not in get_resources("rosidl_interfaces"):
            raise CliError(f"Unknown package name '{args.package_name}'")
        kinds = _kinds(args)
        print("\n".join(i for i in _interfaces(args.package_name)
                        if not kinds or i.split("/")[1] in kinds))
        return 0
    if args.verb == "packages":  # the packages with interfaces (of a kind), by name
        kinds = _kinds(args)[:1]
        print("\n".join(p for p in sorted(get_resources("rosidl_interfaces"))
                        if not kinds or any(i.split("/")[1] == kinds[0]
                                            for i in _interfaces(p))))
        return 0
    if args.verb == "list":  # as ros2interface list prints it
        every = [i for p in sorted(get_resources("rosidl_interfaces")) for i in _interfaces(p)]
        wanted = _kinds(args) or ["msg", "srv", "action"]
        for kind, title in (("msg", "Messages"), ("srv", "Services"), ("action", "Actions")):
            if kind in wanted:
                print(f"{title}:")
                for name in every:
                    if name.split("/")[1] == kind:
                        print(f"    {name}")
        return 0
    if args.verb == "proto":  # a message's default values as YAML (a service's request)
        cls = get_interface(args.type, args.type.split("/")[1] if args.type.count("/") == 2
                            else "msg")
        text = to_yaml(cls.Request() if hasattr(cls, "Request") else cls(),
                       truncate_length=None, no_arr=False, no_str=False)
        print(text if args.no_quotes else f'"{text}"')
        return 0
    name = args.type
    if name == "-":
        name = sys.stdin.readline().strip()
        if not name:
            raise CliError("the passed value is empty")
    show_interface(name, not args.no_comments, args.all_comments)
    return 0


PRIMITIVES = {"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
              "uint16", "int32", "uint32", "int64", "uint64", "string", "wstring"}


def _interface_path(name: str) -> str:
    parts = name.split("/")
    if len(parts) != 3:
        raise CliError(f"Invalid name '{name}'. Expected three parts separated by '/'")
    pkg, kind, type_name = parts
    try:
        share = get_package_share_directory(pkg)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Unknown package '{pkg}'") from None
    path = os.path.join(share, kind, f"{type_name}.{kind}")
    if not os.path.isfile(path):
        raise CliError(f"Could not find the interface '{name}'")
    return path


def _comment_start(text: str) -> int:
    """Where a line's comment starts (its '#' outside a quoted string), or -1."""
    quote = None
    for i, ch in enumerate(text):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "'\"":
            quote = ch
        elif ch == "#":
            return i
    return -1


def _nested(code: str, pkg: str) -> str | None:
    """The message type a field line (without its comment) names, if not a primitive
    (pkg/msg/Type)."""
    words = code.split()
    if len(words) < 2 or "=" in code.split(None, 1)[1].split()[0]:
        return None  # (a constant, or no field)
    base = words[0].split("[")[0].split("<=")[0]
    if base in PRIMITIVES:
        return None
    owner, _, type_name = base.rpartition("/")
    return f"{owner or pkg}/msg/{type_name}"


def show_interface(name: str, comments: bool, nested_comments: bool, level: int = 0) -> None:
    """An interface's text as ros2interface show prints it: the file's lines, each nested
    message's definition indented under its field (one tab a level). Without comments, as
    upstream: comment lines and blank lines go, a trailing comment is cut just before its
    text - so a bare '#' line, an indented comment line and the '#' of a trailing comment
    stay, as they do there (tests/data/cli/cli_cases.json)."""
    pkg = name.split("/")[0]
    with open(_interface_path(name)) as f:
        lines = [line.rstrip() for line in f]
    for text in lines:
        shown = text
        separator = text.strip() == "---"
        at = -1 if separator else _comment_start(text)
        if not comments and at >= 0:
            comment = text[at + 1:].strip()
            if comment and at == 0:
                continue  # a comment line (an indented one stays, as upstream)
            if comment and text[:at].strip():
                shown = text[:text.find(comment) - 1].strip()
        if not comments and not shown.strip():
            continue
        print("\t" * level + shown if shown else "")
        nested = None if separator else _nested(text[:at] if at >= 0 else text, pkg)
        if nested:
            show_interface(nested, nested_comments, nested_comments, level + 1)


def pkg_main(args) -> int:
    from ament_index_python import get_resources
    from ament_index_python.packages import get_package_prefix
    packages = get_resources("packages")
    if args.verb == "list":
        print("\n".join(sorted(packages)))
        return 0
    if args.verb == "prefix":
        if args.package_name not in packages:
            raise CliError("Package not found")
        print(get_package_prefix(args.package_name))
        return 0
    if args.verb == "xml":
        return _package_xml(args.package_name, args.tag, packages)
    names = [args.package_name] if args.package_name else sorted(packages)
    if args.package_name and args.package_name not in packages:
        raise CliError("Package not found")
    for pkg in names:
        folder = os.path.join(get_package_prefix(pkg), "lib", pkg)
        if not os.path.isdir(folder):
            continue
        for exe in sorted(os.listdir(folder)):
            path = os.path.join(folder, exe)
            if os.path.isfile(path) and os.access(path, os.X_OK):
                print(path if args.full_path else f"{pkg} {exe}")
    return 0


def _package_xml(package: str, tag: str | None, packages) -> int:
    """ros2pkg's xml: the manifest as its XML parser serializes it (no declaration, no
    comments), or the text of each element `tag` names."""
    import xml.etree.ElementTree as ET

    from ament_index_python.packages import get_package_share_directory
    if package not in packages:
        raise CliError("Package not found")
    path = os.path.join(get_package_share_directory(package), "package.xml")
    if not os.path.isfile(path):
        raise CliError("Package XML manifest not found")
    root = ET.parse(path).getroot()
    if tag is None:
        text = ET.tostring(root, encoding="unicode")
        sys.stdout.write(text if text.endswith("\n") else text + "\n")
        return 0
    found = root.findall(tag)
    if not found:
        raise CliError("XML tag not found")
    for element in found:
        print(element.text)
    return 0
