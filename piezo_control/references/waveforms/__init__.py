"""Reference commands xm(t) with exact first and second derivatives (what eq. (15) consumes).

- :mod:`.waveform`: :class:`Waveform`, the kind and values a generator is given, checked;
- :mod:`.shape`: the same as the compiled code reads it (:class:`WaveShape`) and its point at a
  time (:func:`reference_point`);
- :mod:`.periodic`: sine, square, triangle and step; :mod:`.band`: the sweep (W1), the
  multisine and the noise (W2) of a frequency response;
- :mod:`.edges`: the quintic smoothstep of every edge, corner and fade;
- :mod:`.point`: the reference point the laws take, advanced, interpolated or approached.

Each shape is a compiled scalar function (:mod:`piezo_control.numerics.jit`) of a
:class:`WaveShape`, so the reference generator node (``Waveform.evaluate``) and the offline loop
run the same code.
"""

from piezo_control.references.waveforms.edges import smoothstep, smoothstep_integral
from piezo_control.references.waveforms.point import (
    ReferencePoint,
    approached,
    extrapolated,
    interpolated,
)
from piezo_control.references.waveforms.shape import WAVEFORMS, WaveShape, reference_point
from piezo_control.references.waveforms.waveform import (
    BAND_WAVEFORMS,
    DEFAULT_EDGE_TIME,
    Waveform,
)

__all__ = [
    "BAND_WAVEFORMS", "DEFAULT_EDGE_TIME", "WAVEFORMS", "ReferencePoint", "WaveShape",
    "Waveform", "approached", "extrapolated", "interpolated", "reference_point", "smoothstep",
    "smoothstep_integral",
]
