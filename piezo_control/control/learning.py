"""Learning for periodic references: a plug-in repetitive controller that shapes the law's
reference position, eq. (L1)-(L5).

The memory holds one reference period of N samples; n is the sample's phase index in it. At
each sample the law follows a shaped position and the error of the true reference is stored:

    xm_law = xm + w c[n]       (xm', xm'' unshaped)                             (L1)
    e[n]   = xm - x1                                                             (L2)

and at the end of each period that collected a whole one since the last reset:

    c[n] <- sat_B( Q{ alpha c[n] + gamma (L e)[(n + lead) mod N] } ),  n = 0..N-1 (L3)

with Q a 2nd-order Butterworth low-pass at ``learning_cutoff`` run forward and backward over
the circular buffer (zero phase, |Q|^2 = 1 / (1 + (f/fc)^4)): it stops the learning where the
loop's response leaves the unit disc (the stage's resonance). The learning filter L, applied to
the stored error in (L3) in place of e, inverts the loop's resonance at f_L, w_L = 2 pi f_L:

    (L e)[n] = e[n] + (2 zeta_L / w_L) (e[n+1] - e[n-1]) / (2 T) + (e[n+1] - 2 e[n] + e[n-1])
               / (w_L T)^2                                                       (L4)

a non-causal 3-tap FIR over the circular buffer (1 + 2 zeta_L s / w_L + s^2 / w_L^2 with s by
central differences), so Q may pass the learning up to the mode: the loop's response T from
the law's reference to the position peaks there, and L T stays near 1 below it. f_L = 0 is
L = 1. While a period is learned the adaptive law adapts kappa times slower:

    beta_k, beta_i  ->  kappa beta_k, kappa beta_i                                   (L5)
 The correction acts on the reference, so the law's clamp and anti-windup still hold.
w in [0, 1] ramps up over a period when learning is switched on and down when off (bumpless
both ways); a change of the period or of the reference's shape clears the memory. An update
needs a whole period without the output at its limits: a transient there is not learned, and a
period that reached them scales c by SATURATED_FORGETTING, so that a correction holding the
output at a limit (learned before a load came) unwinds.
docs/control.md has the design and its figures.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.params.config import Config, parameter
from piezo_control.references.scan import ScanPattern
from piezo_control.references.waveforms import Waveform

MEMORY_SAMPLES = 10000  # the longest period the memory holds [samples]
MEMORY_ROWS = 4  # correction c, error e, and two rows (L3) works in
# A period with the output at its limits scales c by this: a correction that holds the output
# there (learned before a load came) unwinds in a few periods instead of locking the learning.
SATURATED_FORGETTING = 0.5
Biquad = tuple[float, float, float, float, float]  # b0, b1, b2, a1, a2 (a0 = 1)
Taps = tuple[float, float, float]  # h_-1, h_0, h_+1 of eq. (L4)


class Learning(StrEnum):
    """What learns the periodic error (parameter ``learning``)."""

    NONE = "none"  # not "off": YAML reads a bare off as false (ros2 param set, -p)
    REPETITIVE = "repetitive"  # eq. (L1)-(L4)


@dataclass(frozen=True)
class LearningConfig(Config):
    """The learning's parameters, eq. (L1)-(L5)."""

    learning: Learning = parameter(
        Learning.NONE, "", "learning of a periodic reference's error, eq. (L1)-(L4): none, or"
        " repetitive (a plug-in repetitive controller); switched without a bump")
    learning_period: float = parameter(
        0.0, "s", "period the memory holds; 0: 1/frequency of the reference generator's"
        " periodic waveform (none for step, constant, sweep), a scan's frame", 0.0, 10.0)
    learning_gain: float = parameter(1.0, "", "gamma of eq. (L3)", 0.0, 2.0)
    learning_lead: float = parameter(0.001, "s", "phase lead of eq. (L3) for the stage's delay",
                                     0.0, 0.1)
    learning_cutoff: float = parameter(
        100.0, "Hz", "corner of the zero-phase Butterworth Q filter of eq. (L3)", 1.0, 1e5)
    learning_bound: float = parameter(30e-6, "m", "B of eq. (L3): |c| <= B", 0.0, 1e-3)
    learning_forgetting: float = parameter(1.0, "", "alpha of eq. (L3); below 1 the memory"
                                           " leaks", 0.0, 1.0)
    learning_filter_frequency: float = parameter(
        0.0, "Hz", "f_L of the learning filter eq. (L4), the inverse of the loop's resonance;"
        " 0: no filter", 0.0, 1e5)
    learning_filter_damping: float = parameter(0.1, "", "zeta_L of eq. (L4)", 0.0, 10.0)
    learning_adaptation: float = parameter(
        1.0, "", "kappa of eq. (L5): factor on the adaptive law's rates beta_k, beta_0..3 while"
        " a periodic reference is learned", 0.0, 1.0)


class LearningGains(NamedTuple):
    """What the compiled step reads of :class:`LearningConfig` and the reference."""

    on: bool
    samples: int  # N of the reference period; 0: nothing to learn
    key: float  # the reference's shape: a change clears the memory
    period: float  # [s] of the reference
    gain: float
    lead: int  # [samples]
    bound: float  # [m]
    forgetting: float
    q: Biquad
    taps: Taps  # of eq. (L4)


class LearningState(NamedTuple):
    """The learning's scalars (its memory is an array of MEMORY_ROWS x MEMORY_SAMPLES)."""

    samples: float = 0.0  # N the memory holds
    key: float = 0.0
    phase: float = 0.0  # in [0, 1) of the period
    collected: float = 0.0  # samples recorded since the memory was cleared or switched on
    weight: float = 0.0  # w of (L1)
    saturated: float = 0.0  # 1 once a sample of this period was at a limit


def butterworth(cutoff: float, dt: float) -> Biquad:
    """2nd-order Butterworth low-pass at ``cutoff`` [Hz] by the prewarped bilinear transform,
    sample period dt [s]: b0, b1, b2, a1, a2."""
    w = math.tan(math.pi * cutoff * dt)
    k = 1.0 + math.sqrt(2.0) * w + w * w
    b0 = w * w / k
    return b0, 2.0 * b0, b0, 2.0 * (w * w - 1.0) / k, (1.0 - math.sqrt(2.0) * w + w * w) / k


def inverse_mode_taps(frequency: float, damping: float, dt: float) -> Taps:
    """The taps of eq. (L4): 1 + 2 zeta s / w + s^2 / w^2 with s by central differences,
    the inverse of a mode at ``frequency`` [Hz] of ``damping`` zeta, sample period dt [s];
    0 Hz gives the identity."""
    if frequency <= 0.0:
        return 0.0, 1.0, 0.0
    wt = 2.0 * math.pi * frequency * dt
    second, first = 1.0 / (wt * wt), damping / wt
    return second - first, 1.0 - 2.0 * second, second + first


PERIODIC = ("sine", "square", "triangle", "multisine", "noise")  # repeat every 1/frequency


def reference_key(waveform: Waveform | ScanPattern | None) -> tuple[float, float]:
    """What the learning knows of a reference generator's waveform or scan.

    Parameters
    ----------
    waveform : Waveform, ScanPattern or None
        The generator's waveform, or its scan (whose frame repeats); None: unknown.

    Returns
    -------
    period : float
        Its period [s], a scan's frame; 0 for one that does not repeat.
    key : float
        Its shape's key: it changes with any of the waveform's parameters.
    """
    if waveform is None:
        return 0.0, 0.0
    if isinstance(waveform, ScanPattern):
        period = waveform.frame_period
    else:
        periodic = waveform.kind in PERIODIC and waveform.frequency > 0.0
        period = 1.0 / waveform.frequency if periodic else 0.0
    return period, float(zlib.crc32(repr(waveform).encode()))


def learning_gains(config: LearningConfig, dt: float, reference_period: float,
                   key: float) -> LearningGains:
    """The gains the compiled learning reads.

    Parameters
    ----------
    config : LearningConfig
        The parameters; a fixed ``learning_period`` overrides the reference's.
    dt : float
        The sample period [s].
    reference_period : float
        The reference's period [s]; 0: not periodic.
    key : float
        The reference's shape key (:func:`reference_key`).

    Returns
    -------
    LearningGains
        ``samples`` 0 when there is no period of 2..MEMORY_SAMPLES samples to learn.
    """
    period = config.learning_period or reference_period
    samples = math.ceil(period / dt - 1e-9) if period > 0.0 else 0
    if samples < 2 or samples > MEMORY_SAMPLES:
        samples, period = 0, 0.0
    return LearningGains(config.learning is Learning.REPETITIVE, samples, key, period,
                         config.learning_gain, round(config.learning_lead / dt),
                         config.learning_bound, config.learning_forgetting,
                         butterworth(config.learning_cutoff, dt),
                         inverse_mode_taps(config.learning_filter_frequency,
                                           config.learning_filter_damping, dt))


def adaptation_factor(config: LearningConfig, learning: LearningGains) -> float:
    """kappa of eq. (L5) while a period is learned, else 1: the factor on the adaptive law's
    rates, so that its estimates, driven by z2 against the shaped reference, do not chase the
    correction (:class:`~piezo_control.control.laws.law.LawSetting`)."""
    return config.learning_adaptation if learning.on and learning.samples else 1.0


@compiled
def biquad(c: Biquad, x: float, s: np.ndarray) -> float:
    """One sample of a biquad, direct form II transposed; its state ``s`` updated in place."""
    y = c[0] * x + s[0]
    s[0] = c[1] * x - c[3] * y + s[1]
    s[1] = c[2] * x - c[4] * y
    return y


@compiled
def zero_phase(c: Biquad, x: np.ndarray, out: np.ndarray, work: np.ndarray) -> None:
    """Q of (L3) on a periodic buffer: forward, then backward, two laps each keeping the
    second, so neither pass leaves a start-up transient."""
    n = x.shape[0]
    s = np.zeros(2)
    for _ in range(2):
        for i in range(n):
            work[i] = biquad(c, x[i], s)
    s[:] = 0.0
    for _ in range(2):
        for i in range(n - 1, -1, -1):
            out[i] = biquad(c, work[i], s)


@compiled
def learning_filter(h: Taps, e: np.ndarray, j: int) -> float:
    """(L e)[j] of eq. (L4) on the periodic buffer ``e`` (j taken modulo its length)."""
    n = e.shape[0]
    return h[0] * e[(j - 1) % n] + h[1] * e[j % n] + h[2] * e[(j + 1) % n]


@compiled
def learning_index(g: LearningGains, s: LearningState) -> int:
    return min(int(s.phase * g.samples), g.samples - 1)


@compiled
def learning_start(g: LearningGains, s: LearningState, memory: np.ndarray) -> LearningState:
    """The state for this sample's gains: a new period or shape clears the memory."""
    if s.samples == g.samples and s.key == g.key:
        return s
    memory[:, :] = 0.0
    return LearningState(float(g.samples), g.key, 0.0, 0.0, 0.0, 0.0)


@compiled
def learning_offset(g: LearningGains, s: LearningState, memory: np.ndarray) -> float:
    """w c[n] of (L1) [m]: the offset on the law's reference position."""
    if g.samples == 0 or s.weight == 0.0:
        return 0.0
    return s.weight * memory[0, learning_index(g, s)]


@compiled
def learning_record(g: LearningGains, s: LearningState, memory: np.ndarray, error: float,
                    dt: float, saturated: bool) -> LearningState:
    """Store e[n] (L2), advance the phase by dt, ramp w, and at the period's end update c (L3).
    A ``saturated`` output restarts the collection: an error the loop could not act on (a
    transient at the limits, a burst of late commands) is not learned and replayed each period;
    the next update waits for a whole period of errors since, and the end of a period that
    saturated scales c by SATURATED_FORGETTING instead.

    Parameters
    ----------
    g : LearningGains
        The gains.
    s : LearningState
        The state before the sample.
    memory : np.ndarray
        MEMORY_ROWS x MEMORY_SAMPLES; e[n] and, at a period's end, c updated in place.
    error : float
        e = xm - x1 of the sample [m].
    dt : float
        The time since the last sample [s].
    saturated : bool
        The sample's command was at a limit.

    Returns
    -------
    LearningState
        The state after the sample.
    """
    return recorded(g, s, memory, error, dt, saturated, True)


@compiled
def learning_pass(g: LearningGains, s: LearningState, memory: np.ndarray,
                  dt: float) -> LearningState:
    """A sample of an open loop (the plant not applying the commands): nothing stored, the
    phase and w move on, the collection restarts as after a saturated output, but the period's
    end does not scale c for it (the loop was not failing to act: it was not acting); the
    memory is touched only by such a scaling an earlier saturated sample of the period owes."""
    return recorded(g, s, memory, 0.0, dt, False, False)


@compiled
def recorded(g: LearningGains, s: LearningState, memory: np.ndarray, error: float, dt: float,
             saturated: bool, learned: bool) -> LearningState:
    """:func:`learning_record` of a sample whose error is ``learned``, else
    :func:`learning_pass`."""
    if g.samples == 0:
        return s
    n = g.samples
    weight = clamp(s.weight + (dt if g.on else -dt) / g.period, 0.0, 1.0)
    collected = s.collected + 1.0 if g.on and learned and not saturated else 0.0
    at_limit = 1.0 if g.on and (saturated or s.saturated) else 0.0
    if g.on and learned:
        memory[1, learning_index(g, s)] = error
    phase = s.phase + dt / g.period
    if phase >= 1.0:
        phase -= math.floor(phase)
        if at_limit:
            for i in range(n):
                memory[0, i] *= SATURATED_FORGETTING
            at_limit = 0.0
        elif g.on and collected >= n:
            work = memory[2, :n]
            errors = memory[1, :n]
            for i in range(n):
                work[i] = (g.forgetting * memory[0, i]
                           + g.gain * learning_filter(g.taps, errors, i + g.lead))
            zero_phase(g.q, work, memory[0, :n], memory[3, :n])
            for i in range(n):
                memory[0, i] = clamp(memory[0, i], -g.bound, g.bound)
    return LearningState(s.samples, s.key, phase, collected, weight, at_limit)


@compiled
def learning_ahead(g: LearningGains, s: LearningState, dt: float) -> LearningState:
    """The state dt later with nothing recorded: where a forecast (P1) reads c."""
    if g.samples == 0:
        return s
    phase = s.phase + dt / g.period
    return LearningState(s.samples, s.key, phase - math.floor(phase), s.collected, s.weight,
                         s.saturated)
