"""ros2 node list|info, ros2 service list|call, ros2 interface show"""

from __future__ import annotations

import os

import yaml
from ament_index_python.packages import PackageNotFoundError, get_package_share_directory

from .common import CliError, CliNode, absolute_node_name, fill, get_interface, hidden


def add_parsers(sub):
    p = sub.add_parser("node", help="Various node related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("list")
    verbs.add_parser("info").add_argument("node_name")
    p.set_defaults(func=node_main)
    p = sub.add_parser("service", help="Various service related sub-commands")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("list").add_argument("-t", "--show-types", action="store_true")
    v = verbs.add_parser("call")
    v.add_argument("service_name")
    v.add_argument("service_type")
    v.add_argument("values", nargs="?", default="{}")
    p.set_defaults(func=service_main)
    p = sub.add_parser("interface", help="Show information about ROS interfaces")
    verbs = p.add_subparsers(dest="verb", required=True)
    verbs.add_parser("show").add_argument("type")
    p.set_defaults(func=interface_main)


def _split(full: str) -> tuple[str, str]:
    ns, _, name = full.rpartition("/")
    return name, ns or "/"


def node_main(args) -> int:
    with CliNode("node") as cli:
        cli.discover()
        if args.verb == "list":
            for name in cli.node_names():
                print(name)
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
    with CliNode("service") as cli:
        cli.discover()
        if args.verb == "list":
            for name, types in sorted(cli.node.get_service_names_and_types()):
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


def interface_main(args) -> int:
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
