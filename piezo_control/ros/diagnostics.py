"""A node's health on ``/diagnostics`` (diagnostic_msgs/DiagnosticArray), about once a second.

The topic is absolute, as diagnostic_updater and diagnostic_aggregator expect; each status is
named by the node's fully qualified name (``/controller``, ``/y/plant``), so two axes stay
apart. The content comes from a ``safety.Report``. A status nobody subscribes to is not sent
(the topic is volatile: a subscriber that joins gets the next one either way).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable

from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from rclpy.node import Node

from piezo_control.safety.diagnostics import Report

TOPIC = "/diagnostics"
PERIOD = 1.0  # [s]


def publisher_counts(node: Node, topics: Iterable[str]) -> dict[str, int]:
    """The publishers of each of ``topics`` (names relative to the node's namespace) on the
    graph: a query for a report, never for a sample (safety.publishers.PublisherWatch)."""
    return {topic: node.count_publishers(node.resolve_topic_name(topic)) for topic in topics}


class DiagnosticsPublisher:
    """A node's report on ``/diagnostics`` every PERIOD, while someone subscribes.

    Parameters
    ----------
    node : Node
        The node: its full name names the status, its clock stamps it.
    report : callable
        ``report()``: the node's safety.Report, asked every PERIOD (a new report period, heard
        or not).
    hardware_id : str
        The status's hardware id (the node's joint).
    """

    def __init__(self, node: Node, report: Callable[[], Report], hardware_id: str) -> None:
        self.node = node
        self.report = report
        self.hardware_id = hardware_id
        self.publisher = node.create_publisher(DiagnosticArray, TOPIC, 10)
        self.timer = node.create_timer(PERIOD, self.publish)

    def publish(self) -> None:
        """Ask for the report and publish it, if a subscriber would receive it."""
        report = self.report()  # a new report period, heard or not
        if self.publisher.get_subscription_count() == 0:
            return  # nobody would receive it: building and sending it is a status's cost
        status = DiagnosticStatus(
            level=bytes([report.level]), name=self.node.get_fully_qualified_name(),
            message=report.message, hardware_id=self.hardware_id,
            values=[KeyValue(key=key, value=value) for key, value in report.values.items()])
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = self.node.get_clock().now().to_msg()
        self.publisher.publish(msg)
