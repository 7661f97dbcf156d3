"""The controller's loop as its diagnostics report it, without ROS: the running law and layers,
the RMS tracking error and the time at a voltage limit over each report period (a running sum,
a count: no allocation per sample), and the publishers of its topics.

A command that sits at a voltage limit for SATURATION_TIME of a report period's samples is the
sign of a reference beyond the stage's range (the controller knows its limits, not the stage's
gain): WARN. A second publisher of an input (displacement: a second plant; reference: a second
generator) or of voltage_command (a second controller on the same stage) is an ERROR.
Each is logged once when it starts and once when it ends.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import replace

from piezo_control.control.config import ControllerConfig
from piezo_control.params.interface import DISPLACEMENT, REFERENCE, VOLTAGE_COMMAND
from piezo_control.safety.diagnostics import ERROR, OK, WARN, Log, Report

SATURATION_TIME = 0.5  # [s] of a report period's samples at a voltage limit: WARN
# what a second publisher of each topic is, for the log and the status
SECOND_PUBLISHER = {
    DISPLACEMENT: "a second plant drives the controller's input",
    REFERENCE: "a second reference generator drives the controller's input",
    VOLTAGE_COMMAND: "a second controller drives the same stage",
}


def layers(config: ControllerConfig) -> dict[str, str]:
    """The running law and layers, as diagnostics values.

    Parameters
    ----------
    config : ControllerConfig
        The controller's configuration.

    Returns
    -------
    dict of str to str
        ``law``, ``feedforward``, ``learning`` (their parameters' values) and ``notch`` (its
        frequency, or none).
    """
    notch = config.notch.notch_frequency
    return {"law": config.mode.value, "feedforward": config.feedforward.feedforward.value,
            "learning": config.learning.learning.value,
            "notch": f"{notch:g} Hz" if notch > 0.0 else "none"}


class LoopHealth:
    """The report period's tracking error and saturation, and the topics' publishers.

    Parameters
    ----------
    config : ControllerConfig
        The configuration: its voltage limits and period (read-only).
    log : callable
        ``log(level, message)``: once when a problem starts and once when it ends.
    """

    def __init__(self, config: ControllerConfig, log: Log) -> None:
        self.voltage_min, self.voltage_max = config.voltage_min, config.voltage_max
        self.period = config.period
        self.log = log
        self._start_period()
        self.saturated = False  # at the last report
        self.publishers: dict[str, int] = {}  # by topic, at the last look

    def _start_period(self) -> None:
        self.samples = 0
        self.error_squares = 0.0  # [m^2] the sum over the period's samples
        self.at_limit = 0  # the period's samples whose command was at a voltage limit

    def sample(self, error: float, command: float) -> None:
        """One sample the law ran on: its tracking error [m] and command [V]."""
        self.samples += 1
        self.error_squares += error * error
        if command <= self.voltage_min or command >= self.voltage_max:
            self.at_limit += 1

    def on_publishers(self, counts: Mapping[str, int]) -> None:
        """The publishers of the controller's topics now (a look each report period): more
        than one of any is logged (WARN) when it appears, and when it is gone (INFO).

        Parameters
        ----------
        counts : mapping of str to int
            The publishers by topic (DISPLACEMENT, REFERENCE, VOLTAGE_COMMAND), the
            controller's own voltage_command publisher counted.
        """
        for topic, count in counts.items():
            before = self.publishers.get(topic, 1)
            self.publishers[topic] = count
            if count > 1 and before <= 1:
                self.log(logging.WARNING, f"{count} publishers of {topic}: "
                         f"{SECOND_PUBLISHER[topic]} (ros2 topic info -v {topic})")
            elif count <= 1 < before:
                self.log(logging.INFO, f"{topic} has one publisher again")

    def report(self, status: Report, config: ControllerConfig) -> Report:
        """``status`` with the period's values, ERROR while a topic has a second publisher, WARN
        (if it was OK) while the command is saturated; a new report period starts.

        Parameters
        ----------
        status : Report
            The controller's report otherwise.
        config : ControllerConfig
            The configuration now (its law and layers).

        Returns
        -------
        Report
            Its values gain ``law``, ``feedforward``, ``learning``, ``notch``, ``rms_error``
            ([m] over the period's samples; none without any), ``at_voltage_limit`` ([s] of the
            period's samples) and ``publishers_<topic>``.
        """
        at_limit = self.at_limit * self.period
        rms = math.sqrt(self.error_squares / self.samples) if self.samples else None
        self._start_period()
        values = {**status.values, **layers(config),
                  "rms_error": "none" if rms is None else f"{rms:.3e}",
                  "at_voltage_limit": f"{at_limit:.3f}",
                  **{f"publishers_{topic}": str(n) for topic, n in self.publishers.items()}}
        report = replace(status, values=values)
        saturated = at_limit >= SATURATION_TIME
        if saturated != self.saturated:
            self.saturated = saturated
            self.log(*((logging.WARNING, self._saturation(at_limit)) if saturated else
                       (logging.INFO, "the command is off its voltage limits again")))
        doubled = [f"{n} publishers of {topic}: {SECOND_PUBLISHER[topic]}"
                   for topic, n in self.publishers.items() if n > 1]
        if doubled:
            return replace(report, level=ERROR, message="; ".join(doubled))
        if saturated and report.level == OK:
            return replace(report, level=WARN, message=self._saturation(at_limit))
        return report

    def _saturation(self, at_limit: float) -> str:
        return (f"saturated: the command sat at a voltage limit ({self.voltage_min:g} V or"
                f" {self.voltage_max:g} V) for {at_limit:.2f} s of the last report period:"
                " the reference may be beyond the stage's range")
