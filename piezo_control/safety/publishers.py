"""A second publisher of a node's topic, without ROS: two loops on one stage (a second plant, a
second reference generator, a second controller started beside the launch). The node counts the
publishers on the graph once a report period, never per sample; more than one of a topic is
logged once when it appears (WARN) and once when it is gone (INFO), and is an ERROR of the
node's status while it lasts.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from dataclasses import replace

from piezo_control.params.interface import DISPLACEMENT, REFERENCE, VOLTAGE_COMMAND
from piezo_control.safety.diagnostics import ERROR, Log, Report

# what a second publisher of each topic is, for the log and the status
SECOND_PUBLISHER = {
    DISPLACEMENT: "a second plant drives the controller's input",
    REFERENCE: "a second reference generator drives the controller's input",
    VOLTAGE_COMMAND: "a second controller drives the same stage",
}


class PublisherWatch:
    """The publishers of a node's topics at the last look (the module docstring).

    Parameters
    ----------
    log : callable
        ``log(level, message)``: once when a second publisher appears and once when it is gone.
    """

    def __init__(self, log: Log) -> None:
        self.log = log
        self.publishers: dict[str, int] = {}  # by topic, at the last look

    def on_publishers(self, counts: Mapping[str, int]) -> None:
        """The publishers of the node's topics now (a look each report period): more than one
        of any is logged (WARN) when it appears, and when it is gone (INFO).

        Parameters
        ----------
        counts : mapping of str to int
            The publishers by topic (keys of SECOND_PUBLISHER), a publisher of the node's own
            counted.
        """
        for topic, count in counts.items():
            before = self.publishers.get(topic, 1)
            self.publishers[topic] = count
            if count > 1 and before <= 1:
                self.log(logging.WARNING, f"{count} publishers of {topic}: "
                         f"{SECOND_PUBLISHER[topic]} (ros2 topic info -v {topic})")
            elif count <= 1 < before:
                self.log(logging.INFO, f"{topic} has one publisher again")

    def values(self) -> dict[str, str]:
        """``publishers_<topic>``: the count of each topic at the last look."""
        return {f"publishers_{topic}": str(n) for topic, n in self.publishers.items()}

    def report(self, status: Report) -> Report | None:
        """``status`` made ERROR, its message what drives the stage twice; None while every topic
        has one publisher or none."""
        doubled = [f"{n} publishers of {topic}: {SECOND_PUBLISHER[topic]}"
                   for topic, n in self.publishers.items() if n > 1]
        return replace(status, level=ERROR, message="; ".join(doubled)) if doubled else None
