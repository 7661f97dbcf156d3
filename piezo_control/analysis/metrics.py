"""Tracking metrics over a window of a run; the demo, the tests, the analysis and the reports
share them. Inputs are per-sample arrays in SI units; errors are reference - displacement.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

SETTLING_BAND = 0.02  # settling within 2 % of the edge's span


def window(time: np.ndarray, start: float, end: float | None = None) -> np.ndarray:
    """Boolean mask of the samples with start <= t (< end).

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    start : float
        The window's start [s].
    end : float or None, optional
        Its end [s], excluded; None: to the last sample.

    Returns
    -------
    numpy.ndarray of bool
    """
    mask = time >= start
    if end is not None:
        mask &= time < end
    return mask


def rms(values: np.ndarray) -> float:
    """Root mean square; NaN for an empty window.

    Parameters
    ----------
    values : numpy.ndarray
        Any unit.

    Returns
    -------
    float
        In the unit of ``values``.
    """
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else float("nan")


def max_abs(values: np.ndarray) -> float:
    """Largest magnitude; NaN for an empty window.

    Parameters
    ----------
    values : numpy.ndarray
        Any unit.

    Returns
    -------
    float
        In the unit of ``values``.
    """
    return float(np.max(np.abs(values))) if values.size else float("nan")


def integral_abs(time: np.ndarray, values: np.ndarray) -> float:
    """Integral of |values| dt by the rectangle rule over the sample periods [unit * s].

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    values : numpy.ndarray
        One per sample, any unit.

    Returns
    -------
    float
        [unit s]; NaN for fewer than two samples.
    """
    if values.size < 2:
        return float("nan")
    return float(np.sum(np.abs(values[:-1]) * np.diff(time)))


@dataclass(frozen=True)
class Edge:
    """Response to one square edge, from the instant the reference crosses mid-level.

    Parameters
    ----------
    time : float
        The crossing [s].
    span : float
        The signed level change [m].
    overshoot : float
        Beyond the new level, in the edge's direction, as a fraction of |span|.
    settling_time : float
        Until the response stays within 2 % of |span| [s]; NaN if never.
    steady_state_error : float
        The mean error over the last 10 % before the next edge [m].
    """

    time: float  # [s]
    span: float  # signed level change [m]
    overshoot: float  # beyond the new level, in the edge's direction, fraction of |span|
    settling_time: float  # [s] until the response stays within 2 % of |span|; NaN if never
    steady_state_error: float  # mean error over the last 10 % before the next edge [m]


def square_edges(time: np.ndarray, reference: np.ndarray, displacement: np.ndarray) -> list[Edge]:
    """Edges of a two-level reference, found where it crosses the middle of its levels.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    reference, displacement : numpy.ndarray
        xm and x1 at each sample [m].

    Returns
    -------
    list of Edge
        One per edge with two samples or more before the next.
    """
    low, high = float(np.min(reference)), float(np.max(reference))
    if high - low <= 0.0:
        return []
    above = reference > 0.5 * (low + high)
    crossings = np.flatnonzero(above[1:] != above[:-1]) + 1
    bounds = [*crossings.tolist(), time.size]
    edges = []
    for start, end in zip(bounds[:-1], bounds[1:]):
        if end - start < 2:
            continue
        # Just after a mid-level crossing the reference is on the side it is heading for.
        rising = bool(above[start])
        target, previous = (high, low) if rising else (low, high)
        span = target - previous
        response = displacement[start:end]
        beyond = (response - target) * np.sign(span)
        outside = np.flatnonzero(np.abs(response - target) > SETTLING_BAND * abs(span))
        if outside.size == 0:
            settling = 0.0
        elif outside[-1] == response.size - 1:
            settling = float("nan")
        else:
            settling = float(time[start + outside[-1] + 1] - time[start])
        tail = response[int(0.9 * response.size):]
        edges.append(Edge(
            time=float(time[start]), span=span,
            overshoot=max(0.0, float(np.max(beyond))) / abs(span),
            settling_time=settling,
            steady_state_error=float(np.mean(target - tail)),
        ))
    return edges


@dataclass(frozen=True)
class Metrics:
    """The tracking and effort figures of one run over [window_start, window_end).

    Parameters
    ----------
    window_start, window_end : float
        The first and last sample time of the window [s].
    rms_error, max_error : float
        Of the error reference - displacement [m].
    iae : float
        Integral of |error| [m s].
    rms_command, peak_command : float
        Of the command [V].
    saturated_time : float
        Time at a voltage limit [s]; NaN without limits.
    edges : int
        Square edges in the window.
    overshoot : float
        The largest edge overshoot, a fraction of the span (NaN without edges).
    settling_time : float
        The longest 2 % settling time [s] (NaN without edges or if unsettled).
    steady_state_error : float
        The largest |steady-state error| of an edge [m].
    """

    window_start: float  # [s]
    window_end: float  # [s]
    rms_error: float  # [m]
    max_error: float  # [m]
    iae: float  # integral of |error| [m s]
    rms_command: float  # [V]
    peak_command: float  # [V]
    saturated_time: float  # time at a voltage limit [s]
    edges: int  # square edges in the window
    overshoot: float  # largest edge overshoot, fraction of the span (NaN without edges)
    settling_time: float  # longest 2 % settling time [s] (NaN without edges or if unsettled)
    steady_state_error: float  # largest |steady-state error| of an edge [m]

    def as_dict(self) -> dict[str, float]:
        """The figures by field name (SI units)."""
        return asdict(self)


def tracking_metrics(
    time: np.ndarray, reference: np.ndarray, displacement: np.ndarray, command: np.ndarray,
    start: float, end: float | None = None, voltage_limits: tuple[float, float] | None = None,
) -> Metrics:
    """All metrics over the window; ``voltage_limits`` (low, high) [V] for the saturated time.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    reference, displacement : numpy.ndarray
        xm and x1 at each sample [m].
    command : numpy.ndarray
        u at each sample [V].
    start : float
        The window's start [s].
    end : float or None, optional
        Its end [s], excluded; None: to the last sample.
    voltage_limits : (float, float) or None, optional
        The command's limits [V]; None: no saturated time (NaN).

    Returns
    -------
    Metrics
        The edge figures only for a square-like reference (most samples at two levels).
    """
    mask = window(time, start, end)
    t, ref, x, u = time[mask], reference[mask], displacement[mask], command[mask]
    error = ref - x
    saturated = float("nan")
    if voltage_limits is not None and t.size > 1:
        at_limit = (u <= voltage_limits[0] + 1e-9) | (u >= voltage_limits[1] - 1e-9)
        saturated = float(np.sum(at_limit[:-1] * np.diff(t)))
    edges = square_edges(t, ref, x) if _two_level(ref) else []
    settling = [e.settling_time for e in edges]
    return Metrics(
        window_start=float(t[0]) if t.size else float("nan"),
        window_end=float(t[-1]) if t.size else float("nan"),
        rms_error=rms(error), max_error=max_abs(error), iae=integral_abs(t, error),
        rms_command=rms(u), peak_command=max_abs(u), saturated_time=saturated,
        edges=len(edges),
        overshoot=max((e.overshoot for e in edges), default=float("nan")),
        settling_time=(float("nan") if not edges or any(np.isnan(settling))
                       else max(settling)),
        steady_state_error=max((abs(e.steady_state_error) for e in edges),
                               default=float("nan")),
    )


def _two_level(reference: np.ndarray) -> bool:
    """True for a square-like reference: most samples sit at its two extreme levels."""
    if reference.size == 0:
        return False
    low, high = np.min(reference), np.max(reference)
    span = high - low
    if span <= 0.0:
        return False
    at_levels = (np.abs(reference - low) < 1e-3 * span) | (np.abs(reference - high) < 1e-3 * span)
    return bool(np.mean(at_levels) > 0.9)


def recovery_time(time: np.ndarray, error: np.ndarray, start: float, end: float,
                  band: float) -> float:
    """Seconds from ``start`` until |error| stays within ``band`` up to ``end``; NaN if never.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    error : numpy.ndarray
        One per sample [m].
    start, end : float
        The window [s].
    band : float
        The band [m].

    Returns
    -------
    float
        [s]; 0 if it never leaves the band, NaN if it is still outside at ``end``.
    """
    mask = window(time, start, end)
    t, e = time[mask], np.abs(error[mask])
    if t.size == 0:
        return float("nan")
    outside = np.flatnonzero(e > band)
    if outside.size == 0:
        return 0.0
    if outside[-1] == t.size - 1:
        return float("nan")
    return float(t[outside[-1] + 1] - start)
