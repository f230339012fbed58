"""What silently ruins a run, said once, loudly, in the node's log: another node with
this node's name in the domain (a second stack), more than one publisher on a topic only
one node should publish, and messages of a size that can never fit."""
from __future__ import annotations

import os


class GraphWatch:
    """`check()` at a slow period (a graph query per call); `report()` for what the node
    finds itself (a message size that never fits). Each finding is logged once (as an
    error) and kept in `findings` for /diagnostics."""

    def __init__(self, node, single_publisher: dict[str, str]):
        """single_publisher: topic -> who should be its only publisher ("the bridge")."""
        self.node = node
        self.single = {node.resolve_topic_name(t): who for t, who in single_publisher.items()}
        self.findings: dict[str, str] = {}

    def report(self, key: str, text: str) -> None:
        """Log `text` as an error the first time `key` is reported."""
        if key not in self.findings:
            self.findings[key] = text
            self.node.get_logger().error(text)

    def check(self) -> None:
        domain = os.environ.get("ROS_DOMAIN_ID", "0")
        me = (self.node.get_name(), self.node.get_namespace())
        same = sum(1 for n in self.node.get_node_names_and_namespaces() if n == me)
        if same > 1:
            name = self.node.get_fully_qualified_name()
            self.report("name", f"{same} nodes named {name} in ROS_DOMAIN_ID={domain}: a second "
                       "stack? Their messages mix and neither run is what it seems; give "
                       "each run its own ROS_DOMAIN_ID (or namespace)")
        for topic, who in self.single.items():
            n = self.node.count_publishers(topic)
            if n > 1:
                self.report(f"publishers {topic}", f"{n} publishers on {topic}, which only "
                           f"{who} should publish (ROS_DOMAIN_ID={domain}): readings from "
                           "different sources mix; give each run its own ROS_DOMAIN_ID")

    def refused(self, exc: Exception, what: str, text) -> None:
        """Messages refused for their size (contract.SizeMismatch; other refusals are
        only counted): said once per size. `text(got, expected)` gives the line; it is
        called only then, so a flood of other bad messages formats nothing."""
        got = getattr(exc, "got", None)
        if got is not None and f"size {what} {got}" not in self.findings:
            self.report(f"size {what} {got}", text(got, exc.expected))

    def events(self, topic: str, publisher: bool):
        """Event callbacks for a publisher (or subscription) on `topic` that say an
        incompatible peer once, loudly, and keep it for /diagnostics (rclpy's default
        only logs a warning; then nothing passes between the two, silently after)."""
        from rclpy.event_handler import PublisherEventCallbacks, SubscriptionEventCallbacks
        from rclpy.qos import QoSPolicyKind

        def incompatible(status) -> None:
            try:
                policy = QoSPolicyKind(status.last_policy_kind).name
            except ValueError:
                policy = str(status.last_policy_kind)
            peer = "subscription" if publisher else "publisher"
            self.report(f"qos {topic}", f"a {peer} on {topic} has an incompatible QoS "
                        f"({policy}): no message passes between them. Give both sides "
                        "matching QoS (e.g. command_reliability, or the reader's "
                        "--qos-reliability)")
        make = PublisherEventCallbacks if publisher else SubscriptionEventCallbacks
        return make(incompatible_qos=incompatible)
