"""Reference commands xm(t) with exact first and second derivatives (what eq. (15) consumes).

Every waveform is ``offset + amplitude * shape(t)`` with ``shape`` in [-1, 1], as on a function
generator: the paper's "square 0-50 um" is ``amplitude = offset = 25e-6`` m, its "sine +/-50 um"
is ``amplitude = 50e-6``, ``offset = 0``.

Edges are smoothed so that xm'' stays finite: each square edge and each triangle corner follows
the quintic smoothstep E(s) = 10 s^3 - 15 s^4 + 6 s^5 over ``edge_time`` seconds, whose first and
second derivatives vanish at both ends (position, velocity and acceleration are continuous; the
peak acceleration of a square edge is 5.77 * 2 * amplitude / edge_time^2).

For a frequency response: ``sweep`` is a logarithmic chirp from ``frequency`` (f0) to
``frequency_end`` (f1) over ``sweep_time`` T, repeated, faded in and out over ``edge_time``:

    x = W(t) sin(phi(t)),  phi = 2 pi f0 L (exp(t / L) - 1),  L = T / ln(f1 / f0)      (W1)

(the instantaneous frequency phi' / 2 pi = f0 exp(t / L) runs from f0 to f1; W is the product of a
rising and a falling smoothstep). ``multisine`` and ``noise`` are sums of equal sines at every
harmonic k f0 from f0 to f1, periodic in 1 / f0 (no leakage in a DFT of whole periods), faded in
over ``edge_time``:

    x = W(t) S(t) / max|S|,  S = sum_k sin(2 pi k f0 t + phi_k)                         (W2)

with Schroeder's phases phi_k = -pi k (k - 1) / n for ``multisine`` (a low crest factor) and phases
uniform from ``seed`` (Park-Miller's generator) for ``noise``: periodic band-limited noise with a
flat spectrum. max|S| is taken on 32 points per cycle of f1 (the true peak is within 0.5 %).

Each shape is a compiled scalar function (:mod:`piezo_control.numerics.jit`) of a
:class:`WaveShape`, so the reference generator node (``Waveform.evaluate``) and the offline loop run
the same code.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

import numpy as np

from piezo_control.numerics.jit import compiled

WAVEFORMS = ("sine", "square", "triangle", "step", "constant", "sweep", "multisine", "noise")
BAND_WAVEFORMS = ("sweep", "multisine", "noise")  # of frequency_end, sweep_time, seed
SINE, SQUARE, TRIANGLE, STEP, CONSTANT, SWEEP, MULTISINE, NOISE = range(8)  # WaveShape.kind
DEFAULT_EDGE_TIME = 0.01  # [s]
MAX_HARMONICS = 2000  # of a multisine: its cost per sample
PEAK_SAMPLES = 32  # per cycle of f1, where max|S| of (W2) is taken
RANDOM_MODULUS, RANDOM_MULTIPLIER = 2147483647, 16807  # Park & Miller's minimal standard


class ReferencePoint(NamedTuple):
    """xm [m], xm' [m/s], xm'' [m/s^2] at one instant (a tuple: the compiled laws take it).

    Parameters
    ----------
    position : float
        xm [m].
    velocity : float
        xm' [m/s].
    acceleration : float
        xm'' [m/s^2].
    """

    position: float
    velocity: float
    acceleration: float

    def extrapolated(self, dt: float) -> ReferencePoint:
        """The point dt seconds later (:func:`extrapolated`).

        Parameters
        ----------
        dt : float
            How far ahead [s].

        Returns
        -------
        ReferencePoint
        """
        return extrapolated(self, dt)


@compiled
def extrapolated(point: ReferencePoint, dt: float) -> ReferencePoint:
    """The point dt seconds later by its second-order Taylor expansion (a reference that
    arrives at a lower rate than the samples, or between them, is advanced to the sample).

    Parameters
    ----------
    point : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2].
    dt : float
        How far ahead [s] (negative: back).

    Returns
    -------
    ReferencePoint
        The point at dt, its acceleration held.
    """
    return ReferencePoint(
        point.position + dt * (point.velocity + 0.5 * dt * point.acceleration),
        point.velocity + dt * point.acceleration,
        point.acceleration,
    )


def interpolated(a: ReferencePoint, b: ReferencePoint, h: float, t: float) -> ReferencePoint:
    """The point t seconds after ``a`` on the quintic that meets ``a`` and ``b`` (h seconds
    later) in position, velocity and acceleration: exact on a square edge's smoothstep. Not
    compiled: the controller calls it from Python once a sample, where a compiled call's
    dispatch costs more than the arithmetic.

    Parameters
    ----------
    a, b : ReferencePoint
        The points at both ends: xm [m], xm' [m/s], xm'' [m/s^2].
    h : float
        b's time after a's [s], > 0.
    t : float
        The time after a's [s].

    Returns
    -------
    ReferencePoint
        The quintic's point at t.
    """
    gap = b.position - (a.position + h * (a.velocity + 0.5 * h * a.acceleration))
    slope = h * (b.velocity - (a.velocity + h * a.acceleration))
    bend = h * h * (b.acceleration - a.acceleration)
    c3 = (20.0 * gap - 8.0 * slope + bend) / (2.0 * h**3)
    c4 = (-30.0 * gap + 14.0 * slope - 2.0 * bend) / (2.0 * h**4)
    c5 = (12.0 * gap - 6.0 * slope + bend) / (2.0 * h**5)
    return ReferencePoint(
        a.position + t * (a.velocity + t * (0.5 * a.acceleration + t * (c3 + t * (c4 + t * c5)))),
        a.velocity + t * (a.acceleration + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5))),
        a.acceleration + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5)),
    )


@compiled
def smoothstep(s: float) -> tuple[float, float, float]:
    """Quintic smoothstep E(s) and its first two derivatives, clamped outside [0, 1].

    Parameters
    ----------
    s : float
        The fraction of the edge travelled.

    Returns
    -------
    e, de, dde : float
        E(s), dE/ds and d2E/ds2.
    """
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


def approached(origin: float, target: ReferencePoint, t: float,
               duration: float) -> ReferencePoint:
    """``target`` reached from rest at ``origin`` [m] over ``duration`` [s], t seconds in:
    origin + E(t / duration) (target - origin), with its derivatives (E the quintic smoothstep,
    so position, velocity and acceleration join both ends without a step).

    Parameters
    ----------
    origin : float
        The position at rest at t = 0 [m].
    target : ReferencePoint
        The point reached: xm [m], xm' [m/s], xm'' [m/s^2].
    t : float
        The time since the start [s].
    duration : float
        Of the approach [s], > 0.

    Returns
    -------
    ReferencePoint
        The point at t.
    """
    e, de, dde = smoothstep(t / duration)
    gap = target.position - origin
    return ReferencePoint(
        origin + e * gap,
        e * target.velocity + de * gap / duration,
        e * target.acceleration + 2.0 * de * target.velocity / duration
        + dde * gap / duration**2,
    )


@compiled
def smoothstep_integral(s: float) -> float:
    """Integral of E from 0 to s, for s in [0, 1]: s^6 - 3 s^5 + 2.5 s^4.

    Parameters
    ----------
    s : float
        In [0, 1].

    Returns
    -------
    float
        The integral.
    """
    # a float exponent: the C library's pow, as CPython's float ** int (numba would multiply)
    return s**4.0 * (2.5 - 3.0 * s + s * s)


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
def faded(fade: tuple[float, float, float], shape: tuple[float, float, float]
          ) -> tuple[float, float, float]:
    """The product W s and its first two derivatives (Leibniz)."""
    w, dw, ddw = fade
    s, ds, dds = shape
    return w * s, dw * s + w * ds, ddw * s + 2.0 * dw * ds + w * dds


@compiled
def fade_in(tau: float, t: float) -> tuple[float, float, float]:
    e, de, dde = smoothstep(t / tau)
    return e, de / tau, dde / tau**2.0


@compiled
def sweep(f0: float, f1: float, duration: float, tau: float, t: float
          ) -> tuple[float, float, float]:
    """(W1), repeated every ``duration``, faded in and out over ``tau``."""
    t = t % duration
    rate = duration / math.log(f1 / f0)  # L
    growth = math.exp(t / rate)
    phase = 2.0 * math.pi * f0 * rate * (growth - 1.0)
    speed = 2.0 * math.pi * f0 * growth  # phi'
    s, c = math.sin(phase), math.cos(phase)
    chirp = (s, speed * c, speed / rate * c - speed * speed * s)
    rise, (fall, dfall, ddfall) = fade_in(tau, t), fade_in(tau, duration - t)
    return faded(faded(rise, (fall, -dfall, ddfall)), chirp)


@compiled
def harmonic_phase(seed: int, k: int, n: int, state: int) -> tuple[float, int]:
    """(phi_k of (W2), the generator's next state): Schroeder's for seed < 0, else uniform."""
    if seed < 0:
        return -math.pi * k * (k - 1) / n, state
    state = (RANDOM_MULTIPLIER * state) % RANDOM_MODULUS
    return 2.0 * math.pi * state / RANDOM_MODULUS, state


@compiled
def harmonics(f0: float, f1: float, seed: int, t: float) -> tuple[float, float, float]:
    """S of (W2) and its first two derivatives; ``seed`` < 0: Schroeder's phases."""
    n = int(math.floor(f1 / f0 * (1.0 + 1e-12)))
    state = seed % (RANDOM_MODULUS - 1) + 1
    total, rate, curvature = 0.0, 0.0, 0.0
    for k in range(1, n + 1):
        phase, state = harmonic_phase(seed, k, n, state)
        w = 2.0 * math.pi * f0 * k
        s, c = math.sin(w * t + phase), math.cos(w * t + phase)
        total += s
        rate += w * c
        curvature -= w * w * s
    return total, rate, curvature


@compiled
def harmonics_peak(f0: float, f1: float, seed: int) -> float:
    """max|S| over one period 1 / f0, on PEAK_SAMPLES points per cycle of f1."""
    points = int(math.ceil(PEAK_SAMPLES * f1 / f0))
    peak = 0.0
    for i in range(points):
        peak = max(peak, abs(harmonics(f0, f1, seed, i / (points * f0))[0]))
    return peak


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
