"""Liveness of an input stream: :class:`Watchdog` expires once nothing came for longer than
its timeout; :func:`watched_report` says so in a node's report. Times are seconds of a
monotonic clock supplied by the caller: liveness is real time, whatever clock the stamps
run on.
"""

from __future__ import annotations

from piezo_control.safety.diagnostics import OK, WARN, Report


class Watchdog:
    """Expires when no input came for longer than ``timeout`` seconds since the last one.

    Not armed before the first input (``waiting``): a node that never got any has nothing to
    lose. ``trips`` counts the outages.

    Parameters
    ----------
    timeout : float
        The longest silence that is not an outage [s].
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.last: float | None = None
        self.expired = False
        self.trips = 0

    @property
    def waiting(self) -> bool:
        """No input yet: not armed."""
        return self.last is None

    def feed(self, now: float) -> bool:
        """An input arrived at ``now``; True if it ends an outage.

        Parameters
        ----------
        now : float
            The monotonic clock [s].

        Returns
        -------
        bool
            It ends an outage.
        """
        resumed = self.expired
        self.last, self.expired = now, False
        return resumed

    def check(self, now: float) -> bool:
        """True once per outage: when the input has just been silent for longer than timeout.

        Parameters
        ----------
        now : float
            The monotonic clock [s].

        Returns
        -------
        bool
            An outage starts now (``trips`` counts it).
        """
        if self.expired or self.last is None or now - self.last <= self.timeout:
            return False
        self.expired = True
        self.trips += 1
        return True


def watched_report(watchdog: Watchdog, stream: str, held: float, values: dict[str, str],
                   running: str) -> Report:
    """WARN before the first input and while holding ``held`` volts, else OK with ``running``;
    the values gain the watchdog's (``<stream>_timeouts``, ``<stream>_timeout``, holding).

    Parameters
    ----------
    watchdog : Watchdog
        The stream's.
    stream : str
        The stream's name, e.g. ``"command"``.
    held : float
        What the node holds while the stream is out [V].
    values : dict of str to str
        The report's other values.
    running : str
        The message when all is well.

    Returns
    -------
    Report
    """
    values = {**values, f"{stream}_timeouts": str(watchdog.trips),
              f"{stream}_timeout": f"{watchdog.timeout:g}", "holding": str(watchdog.expired)}
    if watchdog.waiting:
        return Report(WARN, f"waiting for {stream}: holding {held:g} V", values)
    if watchdog.expired:
        return Report(WARN, f"{stream} stopped for over {watchdog.timeout:g} s: holding {held:g} V",
                      values)
    return Report(OK, running, values)
