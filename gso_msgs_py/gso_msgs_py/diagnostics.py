"""One node's status on /diagnostics, the same way for every node of the stack: a
DiagnosticStatus named after the node with its counters as key-values, stamped by the
node clock; what the node's GraphWatch found (a second stack, a second publisher, a size
that never fits) raises the level to WARN, becomes the message unless the node is in
ERROR already, and is listed under `findings`."""
from __future__ import annotations

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue

OK, WARN, ERROR = DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR


def publish_status(node, pub, name: str, hardware_id: str, level, message: str,
                   values: dict, watch=None) -> None:
    if watch is not None:
        values = {**values, "findings": " | ".join(watch.findings.values())}
        if watch.findings and level != ERROR:
            level, message = WARN, next(iter(watch.findings.values()))
    status = DiagnosticStatus(name=name, hardware_id=hardware_id, level=level,
                              message=message)
    status.values = [KeyValue(key=k, value=str(v)) for k, v in values.items()]
    msg = DiagnosticArray(status=[status])
    msg.header.stamp = node.get_clock().now().to_msg()
    pub.publish(msg)
