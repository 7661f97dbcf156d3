"""The function generator's shapes in [-1, 1] with their first two derivatives: sine, square,
triangle and step, their edges and corners smoothed by the quintic smoothstep
(:mod:`.edges`) over ``tau`` seconds.
"""

from __future__ import annotations

import math

from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms.edges import smoothstep, smoothstep_integral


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
