"""ros2 node list|info, ros2 service list|call, ros2 interface show"""

from __future__ import annotations

import os
import sys

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from .common import (
    CliError,
    CliNode,
    absolute_node_name,
    add_strategy_args,
    fill,
    get_interface,
    hidden,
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
    v.add_argument("node_name")
    add_strategy_args(v)
    p.set_defaults(func=node_main)
    p = sub.add_parser("service", help="Various service related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    v = verbs.add_parser("list")
    v.add_argument("-t", "--show-types", action="store_true")
    add_strategy_args(v)
    v = verbs.add_parser("type")
    v.add_argument("service_name")
    add_strategy_args(v)
    v = verbs.add_parser("call")
    v.add_argument("service_name")
    v.add_argument("service_type")
    v.add_argument("values", nargs="?", default="{}")
    p.set_defaults(func=service_main)
    p = sub.add_parser("interface", help="Show information about ROS interfaces")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("show").add_argument("type")
    v = verbs.add_parser("list")
    for flag, name in (("-m", "--only-msgs"), ("-s", "--only-srvs"), ("-a", "--only-actions")):
        v.add_argument(flag, name, action="store_true")
    verbs.add_parser("package").add_argument("package_name")
    p.set_defaults(func=interface_main)
    p = sub.add_parser("pkg", help="Various package related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("list")
    v = verbs.add_parser("executables")
    v.add_argument("package_name", nargs="?")
    v.add_argument("--full-path", action="store_true")
    verbs.add_parser("prefix").add_argument("package_name")
    p.set_defaults(func=pkg_main)


def _split(full: str) -> tuple[str, str]:
    ns, _, name = full.rpartition("/")
    return name, ns or "/"


def node_main(args) -> int:
    with CliNode("node", args) as cli:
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
        full = absolute_node_name(args.node_name)
        if not cli.wait_for_node(full):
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
        for title, items in sections:
            print(f"  {title}:")
            for topic, types in sorted(items):
                print(f"    {topic}: {', '.join(types)}")
        return 0


def service_main(args) -> int:
    with CliNode("service", args) as cli:
        cli.discover(own=args.verb == "call")
        if args.verb == "type":
            name = args.service_name if args.service_name.startswith("/") else \
                "/" + args.service_name
            types = dict(cli.service_names_and_types()).get(name)
            if not types:
                raise CliError(f"Unknown service '{name}'")
            print("\n".join(types))
            return 0
        if args.verb == "list":
            for name, types in sorted(cli.service_names_and_types()):
                if hidden(name):
                    continue
                print(f"{name} [{', '.join(types)}]" if args.show_types else name)
            return 0
        cls = get_interface(args.service_type, "srv")
        request = cls.Request()
        fill(request, yaml.safe_load(args.values))
        name = args.service_name if args.service_name.startswith("/") else "/" + args.service_name
        print(f"requester: making request: {request}\n")
        response = cli.call(cls, name, request, timeout=None)
        print(f"response:\n{response}\n")
        return 0


def _interfaces(package: str) -> list[str]:
    from ament_index_python import get_resource
    content, _ = get_resource("rosidl_interfaces", package)
    names = {line.rsplit(".", 1)[0] for line in content.splitlines() if "/" in line}
    return sorted(f"{package}/{n}" for n in names)


def interface_main(args) -> int:
    from ament_index_python import get_resources
    if args.verb == "package":
        if args.package_name not in get_resources("rosidl_interfaces"):
            raise CliError(f"Unknown package name '{args.package_name}'")
        print("\n".join(_interfaces(args.package_name)))
        return 0
    if args.verb == "list":  # as ros2interface list prints it
        every = [i for p in sorted(get_resources("rosidl_interfaces")) for i in _interfaces(p)]
        wanted = [k for k, flag in (("msg", args.only_msgs), ("srv", args.only_srvs),
                                    ("action", args.only_actions)) if flag] or \
            ["msg", "srv", "action"]
        for kind, title in (("msg", "Messages"), ("srv", "Services"), ("action", "Actions")):
            if kind in wanted:
                print(f"{title}:")
                for name in every:
                    if name.split("/")[1] == kind:
                        print(f"    {name}")
        return 0
    parts = args.type.split("/")
    if len(parts) != 3:
        raise CliError(f"Invalid name '{args.type}': expected <pkg>/<msg|srv|action>/<Type>")
    pkg, kind, name = parts
    try:
        share = get_package_share_directory(pkg)
    except (PackageNotFoundError, ValueError):
        raise CliError(f"Unknown package '{pkg}'") from None
    path = os.path.join(share, kind, f"{name}.{kind}")
    if not os.path.isfile(path):
        raise CliError(f"Could not find the interface '{args.type}'")
    with open(path) as f:
        print(f.read(), end="")
    return 0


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
