"""The open-loop record `piezo identify` fits, as a program of commands in volts: what the
``excitation`` node publishes in answer to each displacement sample, and the offline
reproduction's identification record.

The identification program is three sections, each followed by REST seconds of 0 V (the stage
settles, and `piezo identify` finds the sections again at the rests,
piezo_control.analysis.identify.record_sections):

1. ``friction``: sines of ``amplitude`` and 3/7 of it at 1 Hz, three periods each, one after
   the other: slow enough for the rate-independent hysteresis eq. (H1) and the friction
   eq. (H3)-(H4), and sweeping the velocity both ways at two amplitudes.
2. ``dynamics``: a 1 Hz triangle of 5/7 ``amplitude`` plus a 1/14 ``amplitude`` linear chirp
   from 5 to 150 Hz (:func:`dynamics_command`): eq. (10), whose inertia needs the chirp.
3. ``resonance``: a log sweep of 1/35 ``amplitude`` through the stage's first mode, 20-400 Hz
   (`piezo identify --resonance`, eq. (F2)); small, because friction lowers the mode of a
   larger motion (px300: 170 Hz at 0.2 V, 141 Hz at 1.5 V), and the loop works at small errors.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from piezo_control.params.forecast import ForecastConfig, ForecastSchedule
from piezo_control.references.waveforms import Waveform
from piezo_control.safety.diagnostics import OK, WARN, Report

REST = 0.5  # [s] of 0 V after each section
DEFAULT_AMPLITUDE = 7.0  # [V], the largest command of the program: px300's D/A gives +/-10 V


def dynamics_command(t: np.ndarray, amplitude: float = DEFAULT_AMPLITUDE,
                     duration: float = 6.0) -> np.ndarray:
    """[V] at times ``t`` [s]: a 1 Hz triangle of 5/7 ``amplitude`` (20 ms corners) plus a 1/14
    ``amplitude`` linear chirp from 5 to 150 Hz over ``duration``.

    Parameters
    ----------
    t : numpy.ndarray
        Times from the section's start [s].
    amplitude : float, optional
        The program's largest command [V]; DEFAULT_AMPLITUDE by default.
    duration : float, optional
        Of the chirp [s]; 6 s by default.

    Returns
    -------
    numpy.ndarray
        The command at each time [V].
    """
    triangle = Waveform("triangle", amplitude * 5.0 / 7.0, 0.0, 1.0, edge_time=0.02)
    f0, f1 = 5.0, 150.0
    chirp = amplitude / 14.0 * np.sin(2 * np.pi * (f0 * t + (f1 - f0) * t**2 / (2 * duration)))
    return np.array([triangle.evaluate(tk).position for tk in t]) + chirp


def friction_command(t: np.ndarray, amplitude: float = DEFAULT_AMPLITUDE) -> np.ndarray:
    """[V]: 1 Hz sines of ``amplitude`` for 3 s, then of 3/7 ``amplitude`` for 3 s.

    Parameters
    ----------
    t : numpy.ndarray
        Times from the section's start [s].
    amplitude : float, optional
        The program's largest command [V]; DEFAULT_AMPLITUDE by default.

    Returns
    -------
    numpy.ndarray
        The command at each time [V].
    """
    return np.where(t < 3.0, amplitude, amplitude * 3.0 / 7.0) * np.sin(2 * math.pi * t)


def resonance_command(t: np.ndarray, amplitude: float = DEFAULT_AMPLITUDE) -> np.ndarray:
    """[V]: a log sweep of 1/35 ``amplitude`` from 20 to 400 Hz over 10 s, faded in and out.

    Parameters
    ----------
    t : numpy.ndarray
        Times from the section's start [s].
    amplitude : float, optional
        The program's largest command [V]; DEFAULT_AMPLITUDE by default.

    Returns
    -------
    numpy.ndarray
        The command at each time [V].
    """
    sweep = Waveform("sweep", amplitude / 35.0, 0.0, 20.0, 0.05, 400.0, 10.0)
    return np.array([sweep.evaluate(tk).position for tk in t])


@dataclass(frozen=True)
class Section:
    """One section of an identification program.

    Parameters
    ----------
    name : str
        ``friction``, ``dynamics`` or ``resonance``.
    duration : float
        Its length [s], the rest after it not counted.
    command : callable (t, amplitude) -> numpy.ndarray
        The command [V] at times t [s] from its start for the program's amplitude [V].
    """

    name: str
    duration: float  # [s], the rest after it not counted
    command: Callable[[np.ndarray, float], np.ndarray]  # (t from its start [s], amplitude) -> V


IDENTIFICATION = (Section("friction", 6.0, friction_command),
                  Section("dynamics", 6.0, dynamics_command),
                  Section("resonance", 10.0, resonance_command))


def program_duration(program: tuple[Section, ...] = IDENTIFICATION) -> float:
    """[s] from the first command to the end of the last rest.

    Parameters
    ----------
    program : tuple of Section, optional
        IDENTIFICATION by default.

    Returns
    -------
    float
        The program's duration [s], REST after each section included.
    """
    return sum(section.duration + REST for section in program)


def program_commands(period: float, amplitude: float = DEFAULT_AMPLITUDE,
                     program: tuple[Section, ...] = IDENTIFICATION) -> np.ndarray:
    """The command [V] of each sample k (held over [k T, (k+1) T)), rests included.

    Parameters
    ----------
    period : float
        The sample period T [s].
    amplitude : float, optional
        The program's largest command [V]; DEFAULT_AMPLITUDE by default.
    program : tuple of Section, optional
        IDENTIFICATION by default.

    Returns
    -------
    numpy.ndarray
        The command of each sample [V].
    """
    parts = []
    for section in program:
        t = np.arange(round(section.duration / period)) * period
        parts += [section.command(t, amplitude), np.zeros(round(REST / period))]
    return np.concatenate(parts)


class ExcitationRuntime:
    """The excitation node's decisions, without ROS: the command answering each displacement
    sample of ``joint``. The program starts at the first sample once its listeners are there
    (``ready``; before, 0 V); samples are then placed by their stamps from that one's, so a
    lost sample shifts nothing, and one whose stamp is not past the latest is answered with
    the latest command (counted as late). A sample of another joint is counted and not
    answered. ``done`` once every command of the program is out.

    In real time (``forecast`` given) a command every ``forecast_period`` is followed by the
    program's own next commands (:meth:`forecast`, the layout of the controller's eq. (P1)): a
    plant whose command is late steps on the program's command for that sample instead of
    holding the one before, so a late command makes no held step and no kink in the record.

    Parameters
    ----------
    period : float
        The plant's sample period [s].
    amplitude : float
        The program's largest command [V].
    joint : str
        The joint whose displacement samples it answers.
    forecast : ForecastConfig, optional
        How far ahead and how often it forecasts; None (lockstep: nothing is late): never.
    """

    def __init__(self, period: float, amplitude: float, joint: str,
                 forecast: ForecastConfig | None = None) -> None:
        self.period = period
        self.amplitude = amplitude
        self.joint = joint
        self.forecast_config = forecast
        self.commands = program_commands(period, amplitude)
        self.first_ns: int | None = None  # the program's first sample
        self.forecasts = ForecastSchedule(self.period)
        self.latest = -1  # the program's sample whose command went out last
        self.counts = {"answered": 0, "late": 0, "malformed": 0, "other_joint": 0}

    @property
    def duration(self) -> float:
        """[s] of the program, its last rest included."""
        return self.commands.size * self.period

    @property
    def done(self) -> bool:
        """Every command of the program is out."""
        return self.latest >= self.commands.size - 1

    def describe(self) -> str:
        """The program, its duration and its largest command, for the log."""
        return (f"excitation: the identification program (friction, dynamics, resonance),"
                f" {self.duration:g} s at {1.0 / self.period:g} Hz, largest command"
                f" {self.amplitude:g} V; it ends after its last sample")

    def on_displacement(self, stamp_ns: int, names: Sequence[str], ready: bool) -> float | None:
        """The command answering this sample, or None (another joint's).

        Parameters
        ----------
        stamp_ns : int
            The sample's stamp [ns].
        names : sequence of str
            Its joint names.
        ready : bool
            The program's listeners are there: it may start.

        Returns
        -------
        float or None
            The command [V]; 0 V before the program starts.
        """
        if self.joint not in names:
            self.counts["other_joint"] += 1
            return None
        self.counts["answered"] += 1
        if self.first_ns is None:
            if not ready:
                return 0.0
            self.first_ns = stamp_ns
        k = round((stamp_ns - self.first_ns) * 1e-9 / self.period)
        if k <= self.latest:
            self.counts["late"] += 1
        self.latest = min(max(k, self.latest), self.commands.size - 1)
        return float(self.commands[self.latest])

    def forecast(self, stamp_ns: int) -> tuple[list[int], list[float]] | None:
        """After the command answering the sample ``stamp_ns``, if a forecast is due
        (``forecast_period``): each later sample's time after it [ns] and the program's command
        for it [V] (past the program's end its last, 0 V). None without a forecast config or with
        forecast_horizon 0, before the program starts, or for a late sample (answered with a
        newer sample's command).

        Parameters
        ----------
        stamp_ns : int
            The stamp of the sample just answered [ns].

        Returns
        -------
        tuple of (list of int, list of float) or None
            The offsets [ns] and the commands [V].
        """
        config = self.forecast_config
        if config is None or self.first_ns is None:
            return None
        k = round((stamp_ns - self.first_ns) * 1e-9 / self.period)
        if k < self.latest or (offsets := self.forecasts.offsets(config, stamp_ns)) is None:
            return None
        ahead = np.minimum(np.arange(k + 1, k + 1 + len(offsets)), self.commands.size - 1)
        return offsets, self.commands[ahead].tolist()

    def malformed(self) -> None:
        """A displacement message no parser reads: counted."""
        self.counts["malformed"] += 1

    def report(self) -> Report:
        """The node's diagnostics: WARN before the program starts and while samples drop.

        Returns
        -------
        Report
            The level, where the program is, and the counts.
        """
        values = {name: str(count) for name, count in self.counts.items()}
        dropped = self.counts["malformed"] + self.counts["other_joint"]
        if self.first_ns is None:
            return Report(WARN, "the program has not started: waiting for the plant's samples"
                          " and the voltage_command subscriptions", values)
        at = f"{(self.latest + 1) * self.period:.3f} of {self.duration:g} s"
        return Report(WARN if dropped else OK, f"program at {at}"
                      + (f"; {dropped} samples dropped" if dropped else ""), values)
