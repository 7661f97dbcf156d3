"""Reference commands xm(t) with exact first and second derivatives (what eq. (15) consumes).

Every waveform is ``offset + amplitude * shape(t)`` with ``shape`` in [-1, 1], as on a function
generator: the paper's "square 0-50 um" is ``amplitude = offset = 25e-6`` m, its "sine +/-50 um"
is ``amplitude = 50e-6``, ``offset = 0``.

Edges are smoothed so that xm'' stays finite: each square edge and each triangle corner follows
the quintic smoothstep E(s) = 10 s^3 - 15 s^4 + 6 s^5 over ``edge_time`` seconds, whose first and
second derivatives vanish at both ends (position, velocity and acceleration are continuous; the
peak acceleration of a square edge is 5.77 * 2 * amplitude / edge_time^2).

Each shape is a compiled scalar function (:mod:`piezo_sim.jit`) of a :class:`WaveShape`, so
the reference generator node (``Waveform.evaluate``) and the offline loop run the same code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from piezo_sim.jit import compiled

WAVEFORMS = ("sine", "square", "triangle", "step", "constant")
SINE, SQUARE, TRIANGLE, STEP = range(4)  # WaveShape.kind: indices into WAVEFORMS
DEFAULT_EDGE_TIME = 0.01  # [s]


class ReferencePoint(NamedTuple):
    """xm [m], xm' [m/s], xm'' [m/s^2] at one instant (a tuple: the compiled laws take it)."""

    position: float
    velocity: float
    acceleration: float

    def extrapolated(self, dt: float) -> ReferencePoint:
        """The point dt seconds later (:func:`extrapolated`)."""
        return extrapolated(self, dt)


@compiled
def extrapolated(point: ReferencePoint, dt: float) -> ReferencePoint:
    """The point dt seconds later by its second-order Taylor expansion (a reference that
    arrives at a lower rate than the samples, or between them, is advanced to the sample)."""
    return ReferencePoint(
        point.position + dt * (point.velocity + 0.5 * dt * point.acceleration),
        point.velocity + dt * point.acceleration,
        point.acceleration,
    )


@compiled
def smoothstep(s: float) -> tuple[float, float, float]:
    """Quintic smoothstep E(s) and its first two derivatives, clamped outside [0, 1]."""
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    s2 = s * s
    return (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - 2.0 * s + s2),
        60.0 * s * (1.0 - 3.0 * s + 2.0 * s2),
    )


@compiled
def smoothstep_integral(s: float) -> float:
    """Integral of E from 0 to s, for s in [0, 1]: s^6 - 3 s^5 + 2.5 s^4."""
    # a float exponent: the C library's pow, as CPython's float ** int (numba would multiply)
    return s**4.0 * (2.5 - 3.0 * s + s * s)


class WaveShape(NamedTuple):
    """A waveform as the compiled functions read it (see :class:`Waveform`)."""

    kind: int  # index into WAVEFORMS
    amplitude: float  # [m]
    offset: float  # [m]
    frequency: float  # [Hz]
    edge_time: float  # [s]


@compiled
def sine(frequency: float, t: float) -> tuple[float, float, float]:
    w = 2.0 * math.pi * frequency
    s, c = math.sin(w * t), math.cos(w * t)
    return s, w * c, -w * w * s


@compiled
def square(frequency: float, tau: float, t: float) -> tuple[float, float, float]:
    """Low for the first half period, high for the second; each edge starts at its instant."""
    period = 1.0 / frequency
    cycle, phase = divmod(t, period)
    if phase >= 0.5 * period:
        e, de, dde = smoothstep((phase - 0.5 * period) / tau)
        sign = 1.0
    elif cycle >= 1.0:  # the falling edge at the start of every period but the first
        e, de, dde = smoothstep(phase / tau)
        e, sign = 1.0 - e, -1.0
    else:
        return -1.0, 0.0, 0.0
    return 2.0 * e - 1.0, sign * 2.0 * de / tau, sign * 2.0 * dde / tau**2.0


@compiled
def triangle(frequency: float, tau: float, t: float) -> tuple[float, float, float]:
    """Velocity is a smoothed square with edges centred on the corners; starts at rest at -1."""
    period = 1.0 / frequency
    half = 0.5 * period
    phase = t % period
    falling = phase > half
    p = period - phase if falling else phase  # mirror: the falling half retraces the rising
    mirrored = p > 0.5 * half  # the rising half is point-symmetric about its middle
    q = half - p if mirrored else p
    if q < 0.5 * tau:  # inside the corner's second half-edge: v = 2 E(1/2 + q/tau) - 1
        s = 0.5 + q / tau
        e, de, _ = smoothstep(s)
        rise = 2.0 * tau * (smoothstep_integral(s) - smoothstep_integral(0.5)) - q
        speed, accel = 2.0 * e - 1.0, 2.0 * de / tau
    else:
        corner = 2.0 * tau * (smoothstep_integral(1.0) - smoothstep_integral(0.5)) - 0.5 * tau
        rise, speed, accel = corner + q - 0.5 * tau, 1.0, 0.0
    span = 2.0 * (2.0 * tau * (smoothstep_integral(1.0) - smoothstep_integral(0.5)) - tau
                  + 0.5 * half)  # raw rise from the minimum to the maximum
    if mirrored:
        rise, accel = span - rise, -accel
    if falling:
        speed = -speed
    scale = 2.0 / span
    return -1.0 + scale * rise, scale * speed, scale * accel


@compiled
def step(tau: float, t: float) -> tuple[float, float, float]:
    e, de, dde = smoothstep(t / tau)
    return 2.0 * e - 1.0, 2.0 * de / tau, 2.0 * dde / tau**2.0


@compiled
def reference_point(w: WaveShape, t: float) -> tuple[float, float, float]:
    """(xm [m], xm' [m/s], xm'' [m/s^2]) at time t [s]: ``offset + amplitude * shape(t)``."""
    if w.kind == SINE:
        shape, rate, curvature = sine(w.frequency, t)
    elif w.kind == SQUARE:
        shape, rate, curvature = square(w.frequency, w.edge_time, t)
    elif w.kind == TRIANGLE:
        shape, rate, curvature = triangle(w.frequency, w.edge_time, t)
    elif w.kind == STEP:
        shape, rate, curvature = step(w.edge_time, t)
    else:  # constant
        shape, rate, curvature = 0.0, 0.0, 0.0
    a = w.amplitude
    return w.offset + a * shape, a * rate, a * curvature


@dataclass(frozen=True)
class Waveform:
    """A periodic reference; ``evaluate(t)`` gives the point at time t [s] from the start."""

    kind: str
    amplitude: float  # [m]
    offset: float  # [m]
    frequency: float  # [Hz]
    edge_time: float = DEFAULT_EDGE_TIME  # [s]
    shape: WaveShape = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if self.kind not in WAVEFORMS:
            raise ValueError(f"unknown waveform {self.kind!r}; known: {', '.join(WAVEFORMS)}")
        for name in ("amplitude", "offset", "frequency", "edge_time"):
            if not math.isfinite(getattr(self, name)):
                raise ValueError(f"{name} must be finite, got {getattr(self, name)}")
        if self.kind in ("sine", "square", "triangle") and not self.frequency > 0.0:
            raise ValueError(f"frequency must be > 0 for a {self.kind}, got {self.frequency}")
        if self.kind in ("square", "triangle", "step") and not self.edge_time > 0.0:
            raise ValueError(f"edge_time must be > 0, got {self.edge_time}")
        if self.kind in ("square", "triangle") and not self.edge_time < 0.5 / self.frequency:
            raise ValueError(
                f"edge_time {self.edge_time} s must be shorter than half a period"
                f" ({0.5 / self.frequency} s)"
            )
        object.__setattr__(self, "shape", WaveShape(  # the dataclass is frozen
            WAVEFORMS.index(self.kind), float(self.amplitude), float(self.offset),
            float(self.frequency), float(self.edge_time)))

    def evaluate(self, t: float) -> ReferencePoint:
        return ReferencePoint(*reference_point(self.shape, t))
