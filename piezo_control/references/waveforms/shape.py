"""A waveform as the compiled code reads it (:class:`WaveShape`), and its point
``offset + amplitude * shape(t)`` at a time or at a range of samples, from the periodic
(:mod:`.periodic`) and band (:mod:`.band`) shapes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms.band import fade_in, faded, harmonics, sweep
from piezo_control.references.waveforms.periodic import sine, square, step, triangle

WAVEFORMS = ("sine", "square", "triangle", "step", "constant", "sweep", "multisine", "noise")
SINE, SQUARE, TRIANGLE, STEP, CONSTANT, SWEEP, MULTISINE, NOISE = range(8)  # WaveShape.kind


class WaveShape(NamedTuple):
    """A waveform as the compiled functions read it (see :class:`Waveform`).

    Parameters
    ----------
    kind : int
        Index into WAVEFORMS.
    amplitude, offset : float
        [m].
    frequency : float
        [Hz].
    edge_time : float
        [s].
    frequency_end : float
        f1 of sweep, multisine, noise [Hz].
    sweep_time : float
        [s].
    seed : int
        The phases of noise.
    scale : float
        1 / max|S| of a multisine or noise (W2).
    """

    kind: int  # index into WAVEFORMS
    amplitude: float  # [m]
    offset: float  # [m]
    frequency: float  # [Hz]
    edge_time: float  # [s]
    frequency_end: float  # [Hz], f1 of sweep, multisine, noise
    sweep_time: float  # [s]
    seed: int  # the phases of noise
    scale: float  # 1 / max|S| of a multisine or noise (W2)


@compiled
def reference_point(w: WaveShape, t: float) -> tuple[float, float, float]:
    """(xm [m], xm' [m/s], xm'' [m/s^2]) at time t [s]: ``offset + amplitude * shape(t)``.

    Parameters
    ----------
    w : WaveShape
        The waveform.
    t : float
        The time from its start [s].

    Returns
    -------
    position, velocity, acceleration : float
        xm [m], xm' [m/s], xm'' [m/s^2].
    """
    if w.kind == SINE:
        shape, rate, curvature = sine(w.frequency, t)
    elif w.kind == SQUARE:
        shape, rate, curvature = square(w.frequency, w.edge_time, t)
    elif w.kind == TRIANGLE:
        shape, rate, curvature = triangle(w.frequency, w.edge_time, t)
    elif w.kind == STEP:
        shape, rate, curvature = step(w.edge_time, t)
    elif w.kind == SWEEP:
        shape, rate, curvature = sweep(w.frequency, w.frequency_end, w.sweep_time,
                                       w.edge_time, t)
    elif w.kind == MULTISINE or w.kind == NOISE:
        seed = w.seed if w.kind == NOISE else -1
        s, ds, dds = harmonics(w.frequency, w.frequency_end, seed, t)
        shape, rate, curvature = faded(fade_in(w.edge_time, t),
                                       (w.scale * s, w.scale * ds, w.scale * dds))
    else:  # constant
        shape, rate, curvature = 0.0, 0.0, 0.0
    a = w.amplitude
    return w.offset + a * shape, a * rate, a * curvature


@compiled
def reference_points(w: WaveShape, start: int, stop: int, period: float,
                     shift: float) -> np.ndarray:
    """Rows (xm, xm', xm'') of samples k = start .. stop-1 at t_k = k period - shift, in one
    call: the numbers :func:`reference_point` gives at each."""
    points = np.empty((max(stop - start, 0), 3))
    for i in range(points.shape[0]):
        points[i, 0], points[i, 1], points[i, 2] = reference_point(w, (start + i) * period
                                                                   - shift)
    return points
