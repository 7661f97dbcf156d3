"""The linearised loop of the adaptive law on the identified mode: its responses, its margins
for a command delay of whole samples, and the learning's convergence (eq. (L3)-(L4)).

The plant is one damped mode behind the zero-order hold, x'' = KE u - wn^2 x - 2 zeta wn x'.
Eq. (15) with the estimates at their initial values and the regressor of the reference
(``regressor: desired``) is, in the error e = x1 - xm, a PD on the measured displacement with
the velocity estimate V(z) (the backward difference through the first-order low-pass of
control/step.py):

    KE_hat u = -(1 + k1 k2) e - (k1 + k2) (V x1 - xm') + (theta1 xm + xm'' + ...)

with the load estimate theta3_hat's integral of z2 = (V + k1) e (eq. (17), beta3) on top,
so the loop gain is L = C P z^-d with C = [(1 + k1 k2) + (k1 + k2) V + I] / KE_hat and d the samples
by which each command comes late (0: applied at its own sample, as the offline core and
lockstep apply it). The law's reference reaches the position through
T = (1 + k1 k2 + theta1) P z^-d / (KE_hat (1 + L)), 1 at DC.

The learning of a periodic reference updates its correction c by c <- Q (alpha c + gamma L_f
z^lead e) (L3); since e moves by -T c, each period multiplies c by
rho = |Q| |alpha - gamma L_f e^{j w lead} T|, which must stay below 1 at every frequency.
"""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from piezo_control.tuning.model import IdentifiedStage


@dataclass(frozen=True)
class Mode:
    """One damped mode: x'' = ke u - wn^2 x - 2 zeta wn x'.

    Parameters
    ----------
    frequency : float
        f_n [Hz].
    damping : float
        zeta.
    ke : float
        [m/(s^2 V)].
    period : float
        The hold's period T [s].
    """

    frequency: float
    damping: float
    ke: float
    period: float

    def scaled(self, mass: float = 1.0, stiffness: float = 1.0, gain: float = 1.0,
               damping: float = 1.0) -> Mode:
        """The mode with its mass, stiffness, gain and damping c scaled."""
        wn2 = (2.0 * math.pi * self.frequency) ** 2 * stiffness / mass
        c = 2.0 * self.damping * damping * 2.0 * math.pi * self.frequency  # c / m [1/s]
        wn = math.sqrt(wn2)
        return Mode(wn / (2.0 * math.pi), c / mass / (2.0 * wn), self.ke * gain / mass,
                    self.period)

    def response(self, z: np.ndarray) -> np.ndarray:
        """P(z), command to position, exactly behind the zero-order hold."""
        ad, bd = _held(self)
        # the position of (zI - A)^-1 b, by the 2 x 2 adjugate
        det = (z - ad[0, 0]) * (z - ad[1, 1]) - ad[0, 1] * ad[1, 0]
        return ((z - ad[1, 1]) * bd[0, 0] + ad[0, 1] * bd[1, 0]) / det


@lru_cache(maxsize=256)
def _held(mode: Mode) -> tuple[np.ndarray, np.ndarray]:
    """The mode's state-space (A, B) behind the zero-order hold."""
    from scipy.signal import cont2discrete

    wn = 2.0 * math.pi * mode.frequency
    a = np.array([[0.0, 1.0], [-wn**2, -2.0 * mode.damping * wn]])
    b = np.array([[0.0], [mode.ke]])
    ad, bd, *_ = cont2discrete((a, b, np.eye(2), np.zeros((2, 1))), mode.period, "zoh")
    return ad, bd


@dataclass(frozen=True)
class Law:
    """The adaptive law's linear part, eq. (15).

    Parameters
    ----------
    k1, k2 : float
        [1/s].
    ke : float
        KE_hat [m/(s^2 V)].
    theta1 : float
        theta1_hat [1/s^2].
    velocity_cutoff : float
        [Hz].
    notch_frequency, notch_quality : float, optional
        The notch (N1) in the output path [Hz] (0: none), its quality.
    beta3 : float, optional
        The load estimate's rate of eq. (17) [1/s^2] (times kappa of (L5) while learning):
        theta3_hat = -beta3 sum z2 T, an integral action; 0 by default.
    leakage : float, optional
        Its leakage [1/s]; 0 by default.
    """

    k1: float
    k2: float
    ke: float
    theta1: float
    velocity_cutoff: float
    notch_frequency: float = 0.0
    notch_quality: float = 2.0
    beta3: float = 0.0
    leakage: float = 0.0

    def notch(self, z: np.ndarray, period: float) -> np.ndarray:
        """(N1), the RBJ notch; 1 without one."""
        if self.notch_frequency <= 0.0:
            return np.ones_like(z)
        w0 = 2.0 * math.pi * self.notch_frequency * period
        alpha = math.sin(w0) / (2.0 * self.notch_quality)
        zi = 1.0 / z
        return ((1.0 - 2.0 * math.cos(w0) * zi + zi**2)
                / ((1.0 + alpha) - 2.0 * math.cos(w0) * zi + (1.0 - alpha) * zi**2))

    def controller(self, z: np.ndarray, period: float) -> np.ndarray:
        """C(z) [V/m]: from the measured position to minus the command (the notch in it)."""
        a = 1.0 - math.exp(-2.0 * math.pi * self.velocity_cutoff * period)
        velocity = a * (1.0 - 1.0 / z) / period / (1.0 - (1.0 - a) / z)
        # theta3_hat of the sample before: -beta3 T z^-1 z2 / (1 - (1 - leakage T) z^-1),
        # z2 = (V + k1) e
        load = self._load(z, period) * (velocity + self.k1)
        return (((1.0 + self.k1 * self.k2) + (self.k1 + self.k2) * velocity + load) / self.ke
                * self.notch(z, period))

    def _load(self, z: np.ndarray, period: float) -> np.ndarray:
        return self.beta3 * period / z / (1.0 - (1.0 - self.leakage * period) / z)

    def forward(self, z: np.ndarray, period: float) -> np.ndarray:
        """From the law's reference xm (only it: xm' and xm'' are not shaped, (L1)) to the
        command, through the notch [V/m]: z1's gain, theta1_hat's and theta3_hat's k1 z1."""
        return ((1.0 + self.k1 * self.k2 + self.theta1 + self._load(z, period) * self.k1)
                / self.ke * self.notch(z, period))


def unit_circle(period: float, points: int = 2000) -> tuple[np.ndarray, np.ndarray]:
    """(f [Hz], z) from near 0 to just below Nyquist."""
    f = np.linspace(0.05, 0.4995 / period, points)
    return f, np.exp(2j * math.pi * f * period)


def loop_gain(mode: Mode, law: Law, z: np.ndarray, delay: int) -> np.ndarray:
    """L = C P z^-delay."""
    return law.controller(z, mode.period) * mode.response(z) * z ** (-float(delay))


def tracking(mode: Mode, law: Law, z: np.ndarray, delay: int) -> np.ndarray:
    """T, from the law's reference to the position."""
    plant = mode.response(z) * z ** (-float(delay))
    return law.forward(z, mode.period) * plant / (1.0 + law.controller(z, mode.period) * plant)


def stable(mode: Mode, law: Law, delay: int) -> bool:
    """No closed-loop pole outside the unit circle: the plant and C are stable, so by Nyquist
    1 + L must not wind around 0 over the whole circle."""
    _, z = unit_circle(mode.period, STABILITY_POINTS)
    return encircles_nothing(1.0 + loop_gain(mode, law, z, delay))


STABILITY_POINTS = 1500  # of the upper half circle for the Nyquist test


def encircles_nothing(return_difference: np.ndarray) -> bool:
    """1 + L over the upper half of the unit circle (0 to Nyquist) winds zero times around 0
    over the whole circle (its conjugate mirrored)."""
    values = np.concatenate([np.conj(return_difference[::-1]), return_difference])
    winding = np.sum(np.diff(np.unwrap(np.angle(values)))) / (2.0 * math.pi)
    return abs(winding) < 0.5 and bool(np.all(np.abs(values) > 1e-9))


@dataclass(frozen=True)
class Margins:
    """Of L at one command delay.

    Parameters
    ----------
    delay : int
        [samples].
    gain : float
        Gain margin [dB] (inf: the phase never crosses -180 degrees where |L| matters).
    phase : float
        Phase margin [degrees] (inf: |L| < 1 everywhere).
    delay_margin : float
        Extra delay the loop takes [samples] (inf: |L| < 1 everywhere).
    stable : bool
        The closed loop at this delay.
    """

    delay: int
    gain: float
    phase: float
    delay_margin: float
    stable: bool


def margins(mode: Mode, law: Law, delay: int) -> Margins:
    """Gain, phase and delay margins of L at ``delay`` samples.

    Parameters
    ----------
    mode : Mode
        The plant.
    law : Law
        The controller.
    delay : int
        Command delay [samples].

    Returns
    -------
    Margins
    """
    f, z = unit_circle(mode.period)
    gain = loop_gain(mode, law, z, delay)
    magnitude, phase = np.abs(gain), np.angle(gain)
    # phase crossings of -180 degrees: where the imaginary part changes sign on the negative axis
    crossing = np.flatnonzero((np.sign(gain.imag[:-1]) != np.sign(gain.imag[1:]))
                              & (gain.real[:-1] < 0.0))
    worst = max((magnitude[i] for i in crossing), default=0.0)
    gain_margin = -20.0 * math.log10(worst) if worst > 0.0 else math.inf
    above = magnitude >= 1.0
    cuts = np.flatnonzero(above[:-1] != above[1:])
    phase_margin, delay_margin = math.inf, math.inf
    for i in cuts:
        pm = math.degrees(math.pi - abs(phase[i]))
        w = 2.0 * math.pi * f[i]
        phase_margin = min(phase_margin, pm)
        delay_margin = min(delay_margin, math.radians(pm) / w / mode.period)
    return Margins(delay, gain_margin, phase_margin, delay_margin, stable(mode, law, delay))


def learning_filter(f: np.ndarray, period: float, frequency: float,
                    damping: float) -> np.ndarray:
    """(L4)'s response: 1 + 2 zeta_L s / w_L + s^2 / w_L^2 by central differences."""
    if frequency <= 0.0:
        return np.ones_like(f, dtype=complex)
    w, wl = 2.0 * math.pi * f * period, 2.0 * math.pi * frequency * period
    return 1.0 + 2j * damping / wl * np.sin(w) + (2.0 * np.cos(w) - 2.0) / wl**2


def q_filter(f: np.ndarray, period: float, cutoff: float) -> np.ndarray:
    """|Q|: a 2nd-order Butterworth low-pass forward and backward (its magnitude squared)."""
    from scipy.signal import butter, freqz

    b, a = butter(2, min(cutoff, 0.499 / period), fs=1.0 / period)
    _, h = freqz(b, a, worN=f, fs=1.0 / period)
    return np.abs(h) ** 2


def convergence(f: np.ndarray, t: np.ndarray, period: float, gain: float, lead: int,
                cutoff: float, filter_frequency: float, filter_damping: float,
                forgetting: float = 1.0) -> np.ndarray:
    """rho(f) of each period of the learning: |Q| |alpha - gamma L_f e^{j w lead} T|; a cutoff
    of 0: without Q."""
    advance = np.exp(2j * math.pi * f * period * lead)
    shaped = gain * learning_filter(f, period, filter_frequency, filter_damping) * advance * t
    q = q_filter(f, period, cutoff) if cutoff > 0.0 else 1.0
    return q * np.abs(forgetting - shaped)


DELAYS = (0, 1, 2, 3)  # [samples] of command delay the margins are stated for
CORNERS = tuple(itertools.product((0.8, 1.2), repeat=3))  # mass, stiffness, gain factors
# The sweep's damping includes the friction's at its amplitude; smaller motions ring longer.
LOW_DAMPING = 0.5


def nominal_mode(stage: IdentifiedStage) -> Mode:
    """The identified mode as tuning.loop takes it."""
    return Mode(stage.frequency, stage.damping, stage.ke, stage.period)


def corner_modes(mode: Mode) -> list[Mode]:
    """Every corner of CORNERS, the mode at LOW_DAMPING, then the mode itself (last)."""
    return ([mode.scaled(*corner) for corner in CORNERS] + [mode.scaled(damping=LOW_DAMPING)]
            + [mode])
