"""The controller's loop as its diagnostics report it, without ROS: the running law and layers,
the RMS tracking error and the time at a voltage limit over each report period (a running sum,
a count: no allocation per sample), and the publishers of its topics.

A command that sits at a voltage limit for SATURATION_TIME of a report period's samples is the
sign of a reference beyond the stage's range (the controller knows its limits, not the stage's
gain): WARN. A second publisher of an input (displacement: a second plant; reference: a second
generator) or of voltage_command (a second controller on the same stage) is an ERROR
(:class:`~piezo_control.safety.publishers.PublisherWatch`, the plant's too).
Each is logged once when it starts and once when it ends.
"""

from __future__ import annotations

import logging
import math
from collections.abc import Mapping
from dataclasses import replace

from piezo_control.control.config import ControllerConfig
from piezo_control.safety.diagnostics import OK, WARN, Log, Report
from piezo_control.safety.publishers import PublisherWatch

SATURATION_TIME = 0.5  # [s] of a report period's samples at a voltage limit: WARN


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
        self.publishers = PublisherWatch(log)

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
        """The publishers of the controller's topics now (:meth:`PublisherWatch.on_publishers`):
        DISPLACEMENT, REFERENCE and VOLTAGE_COMMAND, its own voltage_command publisher counted."""
        self.publishers.on_publishers(counts)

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
                  **self.publishers.values()}
        report = replace(status, values=values)
        saturated = at_limit >= SATURATION_TIME
        if saturated != self.saturated:
            self.saturated = saturated
            self.log(*((logging.WARNING, self._saturation(at_limit)) if saturated else
                       (logging.INFO, "the command is off its voltage limits again")))
        if (doubled := self.publishers.report(report)) is not None:
            return doubled
        if saturated and report.level == OK:
            return replace(report, level=WARN, message=self._saturation(at_limit))
        return report

    def _saturation(self, at_limit: float) -> str:
        return (f"saturated: the command sat at a voltage limit ({self.voltage_min:g} V or"
                f" {self.voltage_max:g} V) for {at_limit:.2f} s of the last report period:"
                " the reference may be beyond the stage's range")
