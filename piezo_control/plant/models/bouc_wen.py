"""Bouc-Wen hysteresis of a piezo actuator (Low & Guo 1995), driving the stage's first mode.

Low & Guo (1995, IEEE Trans. Control Syst. Technol. 3, 245-253) model a piezo actuator as a
mode driven by the voltage less a hysteretic term h, with Bouc-Wen's law for h (n = 1):

    m x'' + c x' + k x = K_E (u - h) - F_L                                      (BW1)
    dh/dt = alpha du/dt - beta |du/dt| h - gamma du/dt |h|                      (BW2)

(their k (d u - h) with h in metres is K_E (u - h) with h in volts: K_E = k d). (BW2) is rate
independent: along a change of u in the direction s = sgn(du), with w = |u - u0| the voltage
travelled and g = s h (h measured along the travel),

    dg/dw = alpha - beta g - gamma |g|                                          (BW3)

whose solution is exponential in w on each side of g = 0:

    g >= 0:  g(w) = g+ + (g0 - g+) exp(-(beta + gamma) w),   g+ = alpha / (beta + gamma)
    g <  0:  g(w) = g- + (g0 - g-) exp(-(beta - gamma) w),   g- = alpha / (beta - gamma),
             until g = 0 at w = ln(1 - g0 / g-) / (beta - gamma)                (BW4)

With beta > |gamma| the loop is bounded: from h = 0, |h| <= alpha / (beta + gamma) (Ikhouane &
Rodellar, "Systems with Hysteresis", Wiley 2007, ch. 3: the bounded, passive class). The
actuator voltage is held over each period, so h changes only at the period's start, by (BW4)
exactly; the mode then follows (M1) of piezo_control.plant.models.mechanics with e = u - h.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.creep import Creep
from piezo_control.plant.models.mechanics import Mechanics


@dataclass(frozen=True)
class BoucWen:
    """(BW1)-(BW2): alpha [V/V], beta and gamma [1/V], the mode, optionally creep.

    Parameters
    ----------
    alpha : float
        The hysteresis' gain on du/dt [V/V], >= 0.
    beta, gamma : float
        Its shape [1/V]: beta > |gamma| (a bounded loop).
    mechanics : Mechanics
        The mode (M1) that e = u - h drives.
    creep : Creep or None, optional
        (C1) on e; None: no creep.

    Raises
    ------
    ValueError
        alpha < 0 or beta <= |gamma|.
    """

    alpha: float
    beta: float  # [1/V]
    gamma: float  # [1/V]
    mechanics: Mechanics
    creep: Creep | None = None

    def __post_init__(self) -> None:
        if not self.alpha >= 0.0:
            raise ValueError(f"alpha must be >= 0, got {self.alpha}")
        if not self.beta > abs(self.gamma):
            raise ValueError(f"beta must be > |gamma| (a bounded loop), got beta {self.beta},"
                             f" gamma {self.gamma}")


@compiled
def hysteresis_after(alpha: float, beta: float, gamma: float, h: float, u0: float,
                     u1: float) -> float:
    """h [V] after the actuator voltage went from u0 to u1 [V], (BW4).

    Parameters
    ----------
    alpha : float
        [V/V] of (BW2).
    beta, gamma : float
        [1/V] of (BW2), beta > |gamma|.
    h : float
        The hysteretic voltage before the change [V].
    u0, u1 : float
        The actuator voltage before and after [V].

    Returns
    -------
    float
        h after the change [V], exact for a change in one direction.
    """
    travel = u1 - u0
    if travel == 0.0:
        return h
    s = 1.0 if travel > 0.0 else -1.0
    w, g = abs(travel), s * h
    if g < 0.0:  # against the travel: towards g- until it crosses 0
        rate = beta - gamma
        limit = alpha / rate
        to_zero = math.log1p(-g / limit) / rate
        if w <= to_zero:
            return s * (limit + (g - limit) * math.exp(-rate * w))
        w, g = w - to_zero, 0.0
    rate = beta + gamma
    limit = alpha / rate
    return s * (limit + (g - limit) * math.exp(-rate * w))
