"""What a preset measures open loop: its hysteresis loop's width and its first mode.

These are the figures the presets are calibrated to (piezo_control.plant.presets) and the tests
check:

- loop width: the actuator driven without the signal chain by a full-range sine, 1 Hz
  (u = u_mid + u_half sin(2 pi t)), one cycle settled; the largest distance between the
  falling and the rising branch at equal u, as a fraction of the displacement's span;
- first mode: a small voltage step from rest at mid-range, sampled every 0.1 ms; the
  displacement's ring-down fitted by a second-order recursion d_k+1 = a1 d_k + a2 d_k-1 + b
  (exact for a linear mode), whose poles r exp(+/- i theta) give the damped frequency
  theta / (2 pi T) and the damping ratio.
"""

from __future__ import annotations

import math

import numpy as np

from piezo_control.plant.presets import Preset
from piezo_control.plant.stage import Stage


def full_range(preset: Preset) -> tuple[float, float]:
    """(mid, half) of the actuator's voltage range [V] (the command range without a chain).

    Parameters
    ----------
    preset : Preset
        The stage.

    Returns
    -------
    mid, half : float
        The range's centre and half width [V].
    """
    amplifier = preset.chain.amplifier
    if amplifier is None:
        return 0.0, max(abs(preset.command_min), abs(preset.command_max))
    return 0.5 * (amplifier.low + amplifier.high), 0.5 * (amplifier.high - amplifier.low)


def hysteresis_loop(preset: Preset, frequency: float = 1.0, cycles: int = 2,
                    period: float = 1e-3) -> tuple[np.ndarray, np.ndarray]:
    """(u [V], x [m]) over the last of ``cycles`` full-range sine cycles, chain off.

    Parameters
    ----------
    preset : Preset
        The stage, driven without its signal chain from rest at mid-range.
    frequency : float, optional
        Of the sine [Hz]; 1 Hz by default.
    cycles : int, optional
        Cycles run; the last is returned.
    period : float, optional
        Sample period [s]; 1 ms by default.

    Returns
    -------
    u, x : numpy.ndarray
        The actuator voltage [V] and the displacement [m] at each sample of the last cycle.
    """
    mid, half = full_range(preset)
    stage = Stage(preset.without_chain())
    stage.reset(mid)
    per_cycle = int(round(1.0 / (frequency * period)))
    u = mid + half * np.sin(2.0 * math.pi * frequency * period * np.arange(cycles * per_cycle))
    x = np.empty_like(u)
    for k, volts in enumerate(u):
        stage.step(float(volts), period)
        x[k] = stage.state[0]
    return u[-per_cycle:], x[-per_cycle:]


def loop_width(preset: Preset, frequency: float = 1.0) -> float:
    """The loop's widest gap between its branches at equal u over the displacement's span.

    Parameters
    ----------
    preset : Preset
        The stage (:func:`hysteresis_loop`).
    frequency : float, optional
        Of the sine [Hz]; 1 Hz by default.

    Returns
    -------
    float
        The width as a fraction of the displacement's span (0.113: 11.3 %).
    """
    u, x = hysteresis_loop(preset, frequency)
    rising = np.gradient(u) > 0.0
    mid, half = full_range(preset)
    grid = np.linspace(mid - 0.95 * half, mid + 0.95 * half, 401)
    branches = []
    for branch in (rising, ~rising):
        order = np.argsort(u[branch])
        branches.append(np.interp(grid, u[branch][order], x[branch][order]))
    return float(np.max(np.abs(branches[1] - branches[0])) / np.ptp(x))


def first_mode(preset: Preset, step: float = 0.5, period: float = 1e-4,
               duration: float = 0.1) -> tuple[float, float]:
    """(damped frequency [Hz], damping ratio) of the ring-down after a ``step`` [V] at mid.

    Parameters
    ----------
    preset : Preset
        The stage, without its signal chain, from rest at mid-range.
    step : float, optional
        The voltage step [V]; 0.5 V by default.
    period : float, optional
        Sample period [s]; 0.1 ms by default.
    duration : float, optional
        The ring-down recorded [s].

    Returns
    -------
    frequency, damping_ratio : float
        The damped natural frequency [Hz] and the damping ratio.
    """
    mid, _ = full_range(preset)
    stage = Stage(preset.without_chain())
    stage.reset(mid)
    x = np.empty(int(round(duration / period)))
    for k in range(x.size):
        stage.step(mid + step, period)
        x[k] = stage.state[0]
    d = (x - x[-1]) / step
    design = np.column_stack([d[1:-1], d[:-2], np.ones(d.size - 2)])
    (a1, a2, _), *_ = np.linalg.lstsq(design, d[2:], rcond=None)
    pole = np.roots([1.0, -a1, -a2])[0]
    theta, decay = abs(np.angle(pole)), -math.log(abs(pole))
    return theta / (2.0 * math.pi * period), decay / math.hypot(theta, decay)
