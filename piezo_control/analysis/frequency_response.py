"""Frequency responses from records: the closed loop's T = Y/R and S = E/R from a run whose
reference is a sweep, multisine or noise (`piezo analyze --frequency-response`), and the stage's
resonance from an open-loop sweep (`piezo identify`).

The estimate is H1 (Bendat & Piersol, Random Data, 2010, sec. 9.1): over Welch segments
(Hann window, half overlapping) of input a and output b,

    H(f) = P_ab(f) / P_aa(f),  gamma^2(f) = |P_ab|^2 / (P_aa P_bb)                    (F1)

kept where the input excites the bin (its power within EXCITED of its peak). Noise on the output
averages out of H1; the coherence gamma^2 says how linear and noise-free each bin is.

The -3 dB bandwidth is the lowest frequency where |T| falls below 1 / sqrt(2), interpolated in
dB over log f between the two bins around it; the peak sensitivity is max |S| in dB, with the
coherence there (near 0: an oscillation of the loop itself, not a response to the reference).

The resonance fit (F2): the magnitude of one damped mode, K w_n^2 / |w_n^2 - w^2 + 2 j zeta w_n w|,
times the zero-order hold's |sinc(f T)| (the command is held over each period), fitted in log
magnitude over the bins within a factor RESONANCE_SPAN of the peak.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path

import numpy as np

EXCITED = 1e-3  # a bin's input power relative to the peak's, below which it is left out
RESONANCE_SPAN = 2.0  # the fit's bins: from f_peak / span to f_peak * span
HALF_POWER = 1.0 / math.sqrt(2.0)


@dataclass(frozen=True)
class FrequencyResponse:
    """An H1 estimate (F1) at the excited bins.

    Parameters
    ----------
    frequency : numpy.ndarray
        The bins [Hz].
    response : numpy.ndarray of complex
        Output over input at each, in their units' ratio (m/m, V/V, m/V).
    coherence : numpy.ndarray
        gamma^2 of (F1) at each, 0..1.
    """

    frequency: np.ndarray  # [Hz], the excited bins
    response: np.ndarray  # complex, output over input
    coherence: np.ndarray  # gamma^2 of (F1), 0..1


def estimate(a: np.ndarray, b: np.ndarray, period: float,
             resolution: float = 1.0) -> FrequencyResponse:
    """H1 of (F1) from input ``a`` to output ``b``, sampled every ``period`` [s], with bins of
    ``resolution`` [Hz] (segments of 1 / resolution seconds).

    Parameters
    ----------
    a, b : numpy.ndarray
        Input and output, one value a sample, equally long.
    period : float
        The sample period [s].
    resolution : float, optional
        The bins' width [Hz]; 1 Hz by default.

    Returns
    -------
    FrequencyResponse
        At the bins the input excites (within EXCITED of its peak power), 0 Hz left out.

    Raises
    ------
    ValueError
        Signals of other shapes, too short for the resolution, not finite, or a constant
        input.
    """
    from scipy.signal import csd, welch

    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    if a.shape != b.shape or a.ndim != 1:
        raise ValueError("input and output must be one-dimensional and of equal length")
    segment = int(round(1.0 / (resolution * period)))
    if not 8 <= segment <= a.size:
        raise ValueError(f"a resolution of {resolution} Hz needs {segment} samples a segment;"
                         f" the record has {a.size}")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(b))):
        raise ValueError("the record has non-finite samples (an open-loop run has no reference)")
    fs = 1.0 / period
    f, paa = welch(a, fs, nperseg=segment)
    _, pbb = welch(b, fs, nperseg=segment)
    _, pab = csd(a, b, fs, nperseg=segment)
    if not np.max(paa) > 0.0:
        raise ValueError("the input is constant: nothing excites the response")
    kept = (paa > EXCITED * np.max(paa)) & (f > 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        coherence = np.where(pbb[kept] > 0.0, np.abs(pab[kept]) ** 2 / (paa[kept] * pbb[kept]),
                             0.0)
    return FrequencyResponse(f[kept], pab[kept] / paa[kept], coherence)


def decibels(response: np.ndarray) -> np.ndarray:
    """20 log10 |response| [dB]."""
    return 20.0 * np.log10(np.maximum(np.abs(response), 1e-300))


@dataclass(frozen=True)
class ClosedLoopResponse:
    """What a closed-loop record says of its loop.

    Parameters
    ----------
    complementary : FrequencyResponse
        T = Y / R.
    sensitivity : FrequencyResponse
        S = E / R, E = R - Y.
    bandwidth : float
        -3 dB of |T| [Hz]; NaN when |T| stays above it in the band.
    peak_sensitivity : float
        max |S| [dB].
    peak_frequency : float
        Where it is [Hz].
    peak_coherence : float
        gamma^2 there: low for an oscillation the reference does not drive.
    """

    complementary: FrequencyResponse  # T = Y / R
    sensitivity: FrequencyResponse  # S = E / R, E = R - Y
    bandwidth: float  # [Hz], -3 dB of |T|; nan when |T| stays above it in the band
    peak_sensitivity: float  # [dB], max |S|
    peak_frequency: float  # [Hz], where it is
    peak_coherence: float  # gamma^2 there: low for an oscillation the reference does not drive

    def as_dict(self) -> dict[str, float | None]:
        """The figures for metrics.json: bandwidth, peak sensitivity and where, the coherence
        there, the band's ends; [Hz] and [dB], None for NaN."""
        def number(value: float) -> float | None:
            return None if math.isnan(value) else float(value)
        f = self.complementary.frequency
        return {"bandwidth_3db_hz": number(self.bandwidth),
                "peak_sensitivity_db": number(self.peak_sensitivity),
                "peak_sensitivity_hz": number(self.peak_frequency),
                "peak_coherence": number(self.peak_coherence),
                "band_low_hz": float(f[0]), "band_high_hz": float(f[-1])}


def closed_loop_response(reference: np.ndarray, displacement: np.ndarray, period: float,
                         resolution: float = 1.0) -> ClosedLoopResponse:
    """T, S, the -3 dB bandwidth and the peak sensitivity of a closed-loop record.

    Parameters
    ----------
    reference, displacement : numpy.ndarray
        xm and x1 at each sample [m].
    period : float
        The sample period [s].
    resolution : float, optional
        The bins' width [Hz]; 1 Hz by default.

    Returns
    -------
    ClosedLoopResponse
    """
    t = estimate(reference, displacement, period, resolution)
    s = estimate(reference, reference - displacement, period, resolution)
    peak = int(np.argmax(np.abs(s.response)))
    return ClosedLoopResponse(t, s, bandwidth(t), float(decibels(s.response)[peak]),
                              float(s.frequency[peak]), float(s.coherence[peak]))


def bandwidth(t: FrequencyResponse) -> float:
    """The lowest frequency [Hz] where |T| crosses below -3 dB, interpolated in dB over log f;
    nan if it never does in the band (or is below it already in the first bin).

    Parameters
    ----------
    t : FrequencyResponse
        T = Y / R.

    Returns
    -------
    float
        [Hz].
    """
    below = np.flatnonzero(np.abs(t.response) < HALF_POWER)
    if below.size == 0 or below[0] == 0:
        return math.nan
    i = below[0]
    db, edge = decibels(t.response[i - 1:i + 1]), 20.0 * math.log10(HALF_POWER)
    logf = np.log10(t.frequency[i - 1:i + 1])
    return float(10.0 ** (logf[0] + (edge - db[0]) / (db[1] - db[0]) * (logf[1] - logf[0])))


@dataclass(frozen=True)
class Resonance:
    """The stage's first mode, (F2) fitted to an open-loop sweep.

    Parameters
    ----------
    frequency : float
        The undamped natural frequency f_n [Hz].
    damping : float
        zeta.
    gain : float
        K, output over input at DC (from command to displacement: [m/V]).
    fit_rms_db : float
        The fit's RMS log-magnitude error [dB].
    """

    frequency: float  # [Hz], the undamped natural frequency f_n of (F2)
    damping: float  # zeta of (F2)
    gain: float  # K of (F2) [output / input at DC]
    fit_rms_db: float  # the fit's RMS log-magnitude error [dB]

    def notch_parameters(self, quality: float) -> dict[str, float]:
        """The controller's notch eq. (N1) on this mode, ``quality`` its centre over its
        -3 dB width (notch itself is switched on by a non-zero notch_frequency).

        Parameters
        ----------
        quality : float
            The notch's centre over its -3 dB width.

        Returns
        -------
        dict of str to float
            ``notch_frequency`` [Hz] and ``notch_quality``.
        """
        return {"notch_frequency": self.frequency, "notch_quality": quality}


def mode_magnitude(f: np.ndarray, gain: float, fn: float, zeta: float,
                   period: float) -> np.ndarray:
    """(F2): one damped mode's magnitude behind the zero-order hold.

    Parameters
    ----------
    f : numpy.ndarray
        Frequencies [Hz].
    gain : float
        K, at DC.
    fn : float
        f_n [Hz].
    zeta : float
        The damping ratio.
    period : float
        The hold's period T [s].

    Returns
    -------
    numpy.ndarray
        |H(f)| in the unit of ``gain``.
    """
    w, wn = 2.0 * math.pi * f, 2.0 * math.pi * fn
    return gain * wn**2 / np.abs(wn**2 - w**2 + 2j * zeta * wn * w) * np.abs(np.sinc(f * period))


def identify_resonance(command: np.ndarray, displacement: np.ndarray, period: float,
                       resolution: float = 1.0) -> Resonance:
    """The stage's first mode from an open-loop record (a sweep through it): (F2) fitted to the
    H1 estimate from command to displacement around its magnitude peak.

    Parameters
    ----------
    command : numpy.ndarray
        u at each sample [V].
    displacement : numpy.ndarray
        x1 at each sample [m].
    period : float
        The sample period [s].
    resolution : float, optional
        The bins' width [Hz]; 1 Hz by default.

    Returns
    -------
    Resonance

    Raises
    ------
    ValueError
        The magnitude peaks at the excited band's edge, or too few bins around the peak.
    """
    from scipy.optimize import least_squares

    g = estimate(command, displacement, period, resolution)
    magnitude = np.abs(g.response)
    peak = int(np.argmax(magnitude))
    f_peak = g.frequency[peak]
    near = (g.frequency > f_peak / RESONANCE_SPAN) & (g.frequency < f_peak * RESONANCE_SPAN)
    if peak in (0, g.frequency.size - 1) or np.count_nonzero(near) < 5:
        raise ValueError(f"no resonance inside the excited band ({g.frequency[0]:g}-"
                         f"{g.frequency[-1]:g} Hz): the magnitude peaks at its edge,"
                         f" {f_peak:g} Hz")
    f, observed = g.frequency[near], np.log(magnitude[near])
    # start: the half-power width of the peak gives zeta ~ width / (2 f_peak)
    half = magnitude[near] > magnitude[peak] * HALF_POWER
    width = max(float(np.ptp(f[half])), g.frequency[1] - g.frequency[0])
    zeta0 = min(max(width / (2.0 * f_peak), 1e-3), 0.5)
    gain0 = magnitude[peak] * 2.0 * zeta0

    def residual(p: np.ndarray) -> np.ndarray:
        return np.log(mode_magnitude(f, math.exp(p[0]), p[1], p[2], period)) - observed

    result = least_squares(residual, [math.log(gain0), f_peak, zeta0],
                           bounds=([-np.inf, f[0], 1e-4], [np.inf, f[-1], 0.9]))
    log_gain, fn, zeta = result.x
    rms_db = float(20.0 / math.log(10.0) * np.sqrt(np.mean(result.fun ** 2)))
    return Resonance(float(fn), float(zeta), math.exp(log_gain), rms_db)


def bode_figure(rows: Sequence[tuple[str, ClosedLoopResponse]], path: Path) -> Path:
    """|T| and |S| [dB] and the phase of T over log f, one line per run; each run's bandwidth
    and peak sensitivity marked.

    Parameters
    ----------
    rows : sequence of (str, ClosedLoopResponse)
        Each run's label and response.
    path : pathlib.Path
        The PNG written.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 6.5))
    magnitude, phase = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    for i, (label, loop) in enumerate(rows):
        t, s, colour = loop.complementary, loop.sensitivity, f"C{i}"
        magnitude.semilogx(t.frequency, decibels(t.response), colour, lw=1.2,
                           label=f"{label}: T = Y/R")
        magnitude.semilogx(s.frequency, decibels(s.response), colour, lw=1.0, ls="--",
                           label=f"{label}: S = E/R")
        phase.semilogx(t.frequency, np.degrees(np.unwrap(np.angle(t.response))), colour, lw=1.2)
        if not math.isnan(loop.bandwidth):
            magnitude.plot(loop.bandwidth, -3.0, "o", color=colour, ms=5)
            magnitude.annotate(f"{loop.bandwidth:.1f} Hz", (loop.bandwidth, -3.0), fontsize=7,
                               xytext=(4, -10 - 9 * i), textcoords="offset points",
                               color=colour)
        magnitude.plot(loop.peak_frequency, loop.peak_sensitivity, "v", color=colour, ms=5)
        magnitude.annotate(f"{loop.peak_sensitivity:.1f} dB", (loop.peak_frequency,
                           loop.peak_sensitivity), fontsize=7, xytext=(4, 4),
                           textcoords="offset points", color=colour)
    magnitude.axhline(-3.0, color="0.6", lw=0.8, ls=":")
    magnitude.axhline(6.0, color="0.6", lw=0.8, ls=":")
    magnitude.set_ylabel("magnitude [dB]")
    magnitude.legend(loc="lower left", fontsize=7)
    magnitude.grid(True, which="both", lw=0.3)
    phase.set_ylabel("phase of T [deg]")
    phase.set_xlabel("frequency [Hz]")
    phase.grid(True, which="both", lw=0.3)
    fig.subplots_adjust(left=0.11, right=0.97, top=0.97, bottom=0.09, hspace=0.08)
    fig.savefig(path, dpi=110)
    return path


def markdown_table(rows: Sequence[tuple[str, ClosedLoopResponse]]) -> str:
    """A Markdown table of the runs' band, bandwidth and peak sensitivity, one row each.

    Parameters
    ----------
    rows : sequence of (str, ClosedLoopResponse)
        Each run's label and response.

    Returns
    -------
    str
        The table's lines.
    """
    lines = ["| run | band [Hz] | -3 dB bandwidth [Hz] | peak sensitivity [dB] | at [Hz] "
             "| coherence there |", "|---|---|---|---|---|---|"]
    for label, loop in rows:
        d = loop.as_dict()
        band = "-" if d["bandwidth_3db_hz"] is None else f"{d['bandwidth_3db_hz']:.1f}"
        lines.append(f"| {label} | {d['band_low_hz']:g}-{d['band_high_hz']:g} | {band} "
                     f"| {loop.peak_sensitivity:.2f} | {loop.peak_frequency:g} "
                     f"| {loop.peak_coherence:.2f} |")
    return "\n".join(lines)
