"""A node's health as diagnostic_msgs/DiagnosticStatus reports it, without ROS: the levels,
one :class:`Report`, the counts since the last one, and a loop's rate problems.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

OK, WARN, ERROR = 0, 1, 2  # the levels of diagnostic_msgs/DiagnosticStatus

Log = Callable[[int, str], None]  # (logging level, message): what a node should log


def unlogged(level: int, message: str) -> None:
    """The Log of a runtime no one reads: it keeps nothing."""


@dataclass(frozen=True)
class Report:
    """One DiagnosticStatus: level (OK/WARN/ERROR), a message, named values.

    Parameters
    ----------
    level : int
        OK, WARN or ERROR.
    message : str
        For people.
    values : dict of str to str
        The status' key-value pairs.
    """

    level: int
    message: str
    values: dict[str, str]


class SinceReport:
    """Counts since the previous report: ``take`` gives each count's increase since its last
    call and starts a new period."""

    def __init__(self) -> None:
        self.last: dict[str, int] = {}

    def take(self, **counts: int) -> dict[str, int]:
        """Each count's increase since the last call.

        Parameters
        ----------
        **counts : int
            The counts now, by name.

        Returns
        -------
        dict of str to int
            Their increase since the last call (since 0 at the first).
        """
        increase = {name: n - self.last.get(name, 0) for name, n in counts.items()}
        self.last = counts
        return increase


def rate_report(report: Report, problems: Sequence[str]) -> Report:
    """``report``, made WARN by the loop's ``problems`` (rate not held) if it was OK.

    Parameters
    ----------
    report : Report
        The node's report otherwise.
    problems : sequence of str
        What says the rate is not held; empty: none.

    Returns
    -------
    Report
        ``report``, or a WARN naming the problems if it was OK and there are some.
    """
    if report.level != OK or not problems:
        return report
    return replace(report, level=WARN, message="not holding the rate: " + "; ".join(problems))
