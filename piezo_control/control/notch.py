"""A notch in the controller's output path for the stage's resonance, eq. (N1): the RBJ
biquad with omega0 = 2 pi f0 T and alpha = sin(omega0) / (2 Q),

    H(z) = (1 - 2 cos(omega0) z^-1 + z^-2) / ((1 + alpha) - 2 cos(omega0) z^-1 + (1 - alpha) z^-2)

(unit gain at 0 Hz, zero at f0, -3 dB width f0 / Q). A change of it starts its state at rest
at the last command (:func:`notch_steady`), so switching it does not bump the output.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from piezo_control.control.learning import Biquad
from piezo_control.numerics.jit import compiled
from piezo_control.params.config import Config, parameter


@dataclass(frozen=True)
class NotchConfig(Config):
    """The notch's parameters: its centre [Hz] and its quality."""

    notch_frequency: float = parameter(
        0.0, "Hz", "centre of the output path's notch, eq. (N1) (the stage's resonance, from"
        " piezo identify of a sweep); 0: no notch", 0.0, 1e5)
    notch_quality: float = parameter(2.0, "", "Q of eq. (N1): centre frequency over the -3 dB"
                                     " width", 0.1, 100.0)

    def coefficients(self, dt: float) -> Biquad:
        """Eq. (N1) normalised to a0 = 1; the identity when off.

        Parameters
        ----------
        dt : float
            The sample period [s].

        Returns
        -------
        Biquad
            b0, b1, b2, a1, a2.
        """
        if self.notch_frequency == 0.0:
            return 1.0, 0.0, 0.0, 0.0, 0.0
        w0 = 2.0 * math.pi * self.notch_frequency * dt
        alpha = math.sin(w0) / (2.0 * self.notch_quality)
        a0, c = 1.0 + alpha, -2.0 * math.cos(w0)
        return 1.0 / a0, c / a0, 1.0 / a0, c / a0, (1.0 - alpha) / a0


@compiled
def notch_steady(c: Biquad, u: float) -> tuple[float, float]:
    """The biquad's state (direct form II transposed) at rest at a constant input u [V]."""
    return u * (1.0 - c[0]), u * (c[2] - c[4])


@compiled
def notch_step(c: Biquad, state: tuple[float, float],
               u: float) -> tuple[float, tuple[float, float]]:
    """One sample of eq. (N1) (the identity when off).

    Parameters
    ----------
    c : Biquad
        b0, b1, b2, a1, a2.
    state : tuple of float
        The direct form II transposed state before [V].
    u : float
        The input [V].

    Returns
    -------
    y : float
        The output [V].
    state : tuple of float
        The state after [V].
    """
    y = c[0] * u + state[0]
    return y, (c[1] * u - c[3] * y + state[1], c[2] * u - c[4] * y)
