"""The band shapes of a frequency response, with their first two derivatives.

``sweep`` is a logarithmic chirp from ``frequency`` (f0) to ``frequency_end`` (f1) over
``sweep_time`` T, repeated, faded in and out over ``edge_time``:

    x = W(t) sin(phi(t)),  phi = 2 pi f0 L (exp(t / L) - 1),  L = T / ln(f1 / f0)      (W1)

(the instantaneous frequency phi' / 2 pi = f0 exp(t / L) runs from f0 to f1; W is the product of a
rising and a falling smoothstep). ``multisine`` and ``noise`` are sums of equal sines at every
harmonic k f0 from f0 to f1, periodic in 1 / f0 (no leakage in a DFT of whole periods), faded in
over ``edge_time``:

    x = W(t) S(t) / max|S|,  S = sum_k sin(2 pi k f0 t + phi_k)                         (W2)

with Schroeder's phases phi_k = -pi k (k - 1) / n for ``multisine`` (a low crest factor) and phases
uniform from ``seed`` (Park-Miller's generator) for ``noise``: periodic band-limited noise with a
flat spectrum. max|S| is taken on 32 points per cycle of f1 (the true peak is within 0.5 %).
"""

from __future__ import annotations

import math

from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms.edges import smoothstep

PEAK_SAMPLES = 32  # per cycle of f1, where max|S| of (W2) is taken
RANDOM_MODULUS, RANDOM_MULTIPLIER = 2147483647, 16807  # Park & Miller's minimal standard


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
