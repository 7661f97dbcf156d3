"""The waveform a reference generator is given (:class:`Waveform`): its kind and values, checked
once, and its points.

Every waveform is ``offset + amplitude * shape(t)`` with ``shape`` in [-1, 1], as on a function
generator: the paper's "square 0-50 um" is ``amplitude = offset = 25e-6`` m, its "sine +/-50 um"
is ``amplitude = 50e-6``, ``offset = 0``. The compiled shapes (:mod:`.shape`) check nothing:
what they cannot take is refused here.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from piezo_control.references.waveforms.band import harmonics_peak
from piezo_control.references.waveforms.point import ReferencePoint
from piezo_control.references.waveforms.shape import (
    MULTISINE,
    NOISE,
    WAVEFORMS,
    WaveShape,
    reference_point,
    reference_points,
)

BAND_WAVEFORMS = ("sweep", "multisine", "noise")  # of frequency_end, sweep_time, seed
DEFAULT_EDGE_TIME = 0.01  # [s]
MAX_HARMONICS = 2000  # of a multisine: its cost per sample


@dataclass(frozen=True)
class Waveform:
    """A periodic reference; ``evaluate(t)`` gives the point at time t [s] from the start.

    Parameters
    ----------
    kind : str
        One of WAVEFORMS.
    amplitude : float
        Half the peak-to-peak excursion [m].
    offset : float
        The excursion's centre [m].
    frequency : float
        Repetition frequency [Hz]; f0 of a band's shapes (> 0 where it is read).
    edge_time : float, optional
        Of a smoothed edge or corner, of a fade [s]; DEFAULT_EDGE_TIME by default.
    frequency_end : float, optional
        f1 of sweep, multisine, noise [Hz].
    sweep_time : float, optional
        One sweep from f0 to f1 [s].
    seed : int, optional
        The phases of noise, >= 0.

    Attributes
    ----------
    shape : WaveShape
        The waveform as the compiled functions read it.

    Raises
    ------
    ValueError
        An unknown kind, a value not finite, or a combination the shape does not take
        (e.g. an edge_time of half the period or more).
    """

    kind: str
    amplitude: float  # [m]
    offset: float  # [m]
    frequency: float  # [Hz]
    edge_time: float = DEFAULT_EDGE_TIME  # [s]
    frequency_end: float = 0.0  # [Hz], f1 of sweep, multisine, noise (frequency is f0)
    sweep_time: float = 0.0  # [s], one sweep from f0 to f1
    seed: int = 0  # noise: its phases
    shape: WaveShape = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in WAVEFORMS:
            raise ValueError(f"unknown waveform {self.kind!r}; known: {', '.join(WAVEFORMS)}")
        for name in ("amplitude", "offset", "frequency", "edge_time"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)}")
        if self.kind in ("sine", "square", "triangle") and not self.frequency > 0.0:
            raise ValueError(f"frequency must be > 0 for a {self.kind}, got {self.frequency}")
        if self.kind in BAND_WAVEFORMS:
            self._check_band()
        if self.kind in ("square", "triangle", "step", "sweep", "multisine", "noise") and not (
                self.edge_time > 0.0):
            raise ValueError(f"edge_time must be > 0, got {self.edge_time}")
        if self.kind in ("square", "triangle") and not self.edge_time < 0.5 / self.frequency:
            raise ValueError(
                f"edge_time {self.edge_time} s must be shorter than half a period"
                f" ({0.5 / self.frequency} s)"
            )
        kind, seed = WAVEFORMS.index(self.kind), -1 if self.kind == "multisine" else self.seed
        scale = (1.0 / harmonics_peak(self.frequency, self.frequency_end, seed)
                 if kind in (MULTISINE, NOISE) else 1.0)
        object.__setattr__(self, "shape", WaveShape(  # the dataclass is frozen
            kind, float(self.amplitude), float(self.offset), float(self.frequency),
            float(self.edge_time), float(self.frequency_end), float(self.sweep_time),
            int(self.seed), scale))

    def _check_band(self) -> None:
        """f0 < f1 (f0 <= f1 for the harmonics), their number bounded, the sweep long enough."""
        f0, f1 = self.frequency, self.frequency_end
        if not 0.0 < f0 <= f1 or (self.kind == "sweep" and f0 == f1):
            raise ValueError(f"a {self.kind} needs 0 < frequency < frequency_end, got {f0},"
                             f" {f1} Hz")
        if self.kind == "sweep" and not self.sweep_time > 2.0 * self.edge_time:
            raise ValueError(f"sweep_time {self.sweep_time} s must be longer than two"
                             f" edge_times ({2.0 * self.edge_time} s)")
        if self.kind != "sweep" and f1 / f0 > MAX_HARMONICS:
            raise ValueError(f"a {self.kind} has at most {MAX_HARMONICS} harmonics:"
                             f" frequency_end / frequency is {f1 / f0:g}")
        if self.seed < 0:
            raise ValueError(f"seed must be >= 0, got {self.seed}")

    def evaluate(self, t: float) -> ReferencePoint:
        """The point at time t [s] from the start: xm [m], xm' [m/s], xm'' [m/s^2]."""
        return ReferencePoint(*reference_point(self.shape, t))

    def samples(self, start: int, stop: int, period: float,
                shift: float = 0.0) -> list[list[float]]:
        """[xm, xm', xm''] of samples start .. stop-1 at t_k = k period - shift, in one call.

        Parameters
        ----------
        start, stop : int
            The samples' range.
        period : float
            The sample period [s].
        shift : float, optional
            Subtracted from each sample time [s]; 0 by default.

        Returns
        -------
        list of [float, float, float]
            xm [m], xm' [m/s], xm'' [m/s^2] of each sample.
        """
        return reference_points(self.shape, start, stop, period, shift).tolist()
