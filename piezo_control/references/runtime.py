"""The reference generator node's decisions, without ROS: the waveform of its configuration
and which references go out at each tick (real time) or /clock (sim time).

The waveform's time is the sample time t_k = k T (T = 1 / rate) from node start, never
restarted in real time, less a shift: a live change of a sine's, square's or triangle's
frequency moves the shift so that the phase at the latest sample stays (xm does not jump; a
change of amplitude or offset moves it, as asked). A new lockstep episode starts from shift 0,
as the offline core does. A scan (piezo_control.references.scan, real time only) names both its
joints in each point (:meth:`ReferenceRuntime.scan_point`); its frame starts at the sample it
was set at.
"""

from __future__ import annotations

import logging
from collections.abc import Mapping
from typing import Any

import numpy as np

from piezo_control.params.config import changes_said
from piezo_control.references.config import ReferenceConfig
from piezo_control.references.scan import ScanPattern, scan_point
from piezo_control.references.waveforms import ReferencePoint
from piezo_control.safety.diagnostics import Log, unlogged

AHEAD = 1000  # [samples] computed at once under sim time, where /clock asks for a few at a time
PHASED = ("sine", "square", "triangle")  # waveforms whose phase a change of frequency keeps
Stamped = tuple[int, float, float, float]  # stamp [ns], xm [m], xm' [m/s], xm'' [m/s^2]


class ReferenceRuntime:
    """``point(k)`` is reference k; ``due(k)`` says which ones go out at sample k (``wake`` at a
    wake-up of the real-time loop, every publish_period): those up to
    ``lookahead`` samples ahead of it not sent yet (the controller needs the references around
    each sample before it), ``on_clock`` the same for a /clock tick (the plant ticks /clock only
    every few samples). ``log`` receives the waveform at start and at each change.

    Parameters
    ----------
    config : ReferenceConfig
        The generator's configuration.
    lookahead : int, optional
        References sent ahead of the sample they are due at [samples]; 0 by default.
    log : callable (level, message) or None, optional
        Where the node's log lines go; None: nowhere.
    scans : bool, optional
        Whether a scan may be set (real time); False: ValueError for one (sim time).
    """

    def __init__(self, config: ReferenceConfig, lookahead: int = 0,
                 log: Log | None = None, scans: bool = True) -> None:
        self.scans = scans
        self._check_scan(config)
        self.config = config
        self.log: Log = unlogged if log is None else log
        self.log(logging.INFO, self.describe())
        self.period = config.period  # [s] rate is read-only
        self.lookahead = lookahead
        self.published_k = -1  # the last sample whose reference is out
        self.clock_k = -1  # the sample of the last /clock
        self._ahead: list[Stamped] = []  # samples _ahead_k, _ahead_k + 1, ...
        self._ahead_k = 0
        self.shift = 0.0  # [s] the waveform's time is k T - shift
        self.latest_k = 0  # the latest sample evaluated
        self.scan_start = 0.0  # [s] a scan's time is k T - scan_start
        # Load every way's compiled code now: the first reference must not wait for it.
        ReferenceConfig.of({}).wave.samples(0, 1, self.period)
        ScanPattern("raster", 1e-6, 1.0, 2).points(np.zeros(1))

    def configure(self, changes: Mapping[str, Any]) -> None:
        """One parameter set, all or nothing: ValueError says why it is refused (a combination
        no waveform takes too, e.g. edge_time against half the period).

        Parameters
        ----------
        changes : mapping of str to value
            The generator's parameters asked for, by name.

        Raises
        ------
        ValueError
            A value or combination refused, or a read-only parameter given.
        """
        before = self.config
        config = self.config.with_changes(changes)
        self._check_scan(config)
        self.config = config
        if config.scan is not None and config.scan != before.scan:
            self.scan_start = self.latest_k * self.period
        wave, new = before.wave, self.config.wave
        if new != wave and wave is not None and new is not None:
            if wave.kind in PHASED and new.kind in PHASED and new.frequency != wave.frequency:
                t = self.latest_k * self.period
                phase = (wave.frequency * (t - self.shift)) % 1.0
                self.shift = t - phase / new.frequency
            self._ahead = []  # computed with the old waveform
        if (said := changes_said(before, self.config)) is not None:  # one line a set
            changed = new != wave or config.scan != before.scan
            self.log(logging.INFO, f"{self.describe()} (set {said})" if changed
                     else f"set {said}")

    def _check_scan(self, config: ReferenceConfig) -> None:
        if config.scan is not None and not self.scans:
            raise ValueError(f"waveform {config.waveform} is a scan: real time only")

    def describe(self) -> str:
        """The waveform and the rate, for the log."""
        c = self.config
        if c.scan is not None:
            return (f"reference: {c.waveform} scan of {', '.join(c.joints)}, {c.scan.size:g} m,"
                    f" centre {c.offset:g} m, {c.lines} lines at {c.frequency:g} Hz (frame"
                    f" {c.scan.frame_period:g} s), published at {c.rate:g} Hz")
        return (f"reference: {c.waveform}, amplitude {c.amplitude:g} m, offset {c.offset:g} m,"
                f" {c.frequency:g} Hz, published at {c.rate:g} Hz")

    def point(self, k: int) -> tuple[ReferencePoint, int]:
        """(xm, xm', xm'') of sample k, and its instant t_k [ns] (time_from_start).

        Parameters
        ----------
        k : int
            The sample's index.

        Returns
        -------
        point : ReferencePoint
            xm [m], xm' [m/s], xm'' [m/s^2] at t_k.
        instant : int
            t_k = k T [ns].
        """
        t = k * self.period
        self.latest_k = k
        return self.config.wave.evaluate(t - self.shift), round(t * 1e9)

    def scan_point(self, k: int) -> tuple[tuple[tuple[float, float], ...], int]:
        """The scan's ((x, y), (x', y'), (x'', y'')) of sample k, and its instant t_k [ns].

        Parameters
        ----------
        k : int
            The sample's index.

        Returns
        -------
        point : tuple of 3 pairs of float
            Both joints' xm [m], xm' [m/s], xm'' [m/s^2] at t_k.
        instant : int
            t_k = k T [ns].
        """
        t = k * self.period
        self.latest_k = k
        x, vx, ax, y, vy, ay = scan_point(self.config.scan.shape, t - self.scan_start)
        return ((x, y), (vx, vy), (ax, ay)), round(t * 1e9)

    def points(self, ks: range) -> list[Stamped]:
        """(stamp [ns], xm, xm', xm'') of each sample of ``ks`` (consecutive) on sim time: the
        numbers ``stamp_ns`` and ``point`` give, computed AHEAD samples at a time, the points in
        one compiled call.

        Parameters
        ----------
        ks : range
            Consecutive sample indices.

        Returns
        -------
        list of (int, float, float, float)
            (stamp [ns], xm [m], xm' [m/s], xm'' [m/s^2]) of each.
        """
        offset = ks.start - self._ahead_k
        if offset < 0 or offset + len(ks) > len(self._ahead):
            self._ahead_k, offset = ks.start, 0
            stop = ks.start + max(len(ks), AHEAD)
            # stamp_ns's round(k * period * 1e9): the same products, rounded half to even
            stamps = np.rint(np.arange(ks.start, stop) * self.period * 1e9).astype(np.int64)
            self._ahead = [(stamp, *point) for stamp, point in zip(
                stamps.tolist(), self.config.wave.samples(ks.start, stop, self.period,
                                                          self.shift))]
        self.latest_k = ks.stop - 1
        return self._ahead[offset:offset + len(ks)]

    def stamp_ns(self, k: int) -> int:
        """Sample k's stamp on sim time: round(k T) [ns]."""
        return round(k * self.period * 1e9)

    def on_clock(self, clock_ns: int) -> range:
        """The samples whose references a /clock of ``clock_ns`` asks for. A tick again (the
        plant still waits for sample 0: the first answer may have gone out before the
        controller's subscription matched) or back (a new episode) answers from it again.

        Parameters
        ----------
        clock_ns : int
            The /clock's time [ns].

        Returns
        -------
        range
            The samples whose references go out now.
        """
        now_k = round(clock_ns * 1e-9 / self.period)
        if now_k <= self.clock_k:
            self.published_k = now_k - 1
            if now_k == 0 and self.shift != 0.0:  # a new episode: the waveform from t = 0
                self.shift, self._ahead = 0.0, []
        self.clock_k = now_k
        return self.due(now_k)

    def wake(self, tick: int) -> tuple[int, range]:
        """Wake-up ``tick`` of the real-time loop, one every publish_period: the sample at its
        deadline and the references that go out then.

        Parameters
        ----------
        tick : int
            The wake-up's index.

        Returns
        -------
        k : int
            The sample at its deadline.
        due : range
            The samples whose references go out then.
        """
        k = tick * self.config.publish_samples
        return k, self.due(k)

    def due(self, k: int) -> range:
        """The samples whose references go out at sample k.

        Parameters
        ----------
        k : int
            The current sample.

        Returns
        -------
        range
            Those up to ``lookahead`` ahead of k not sent yet.
        """
        answer = range(max(self.published_k + 1, k), k + self.lookahead + 1)
        self.published_k = k + self.lookahead
        return answer
