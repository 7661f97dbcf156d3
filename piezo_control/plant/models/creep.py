"""Creep: the slow drift of a piezo stack after a change of voltage, a viscoelastic series.

Croft, Shed & Devasia (2001, ASME J. Dyn. Syst. Meas. Control 123, 35-43) model creep as a
linear system in cascade after the hysteresis: a series of Kelvin-Voigt elements, each a
first-order lag. Here the actuator's effective voltage e [V] (the hysteresis operator's output;
the actuator voltage itself for LuGre, whose hysteresis is in the mechanics) drives

    e_c = e + sum_i c_i,    tau_i dc_i/dt = g_i e - c_i,    i = 1 .. 3          (C1)

and e_c drives the mechanics. Jung & Gweon (2000, Rev. Sci. Instrum. 71, 1896) measured the
creep after a step as logarithmic,

    y(t) = y(t0) [1 + gamma log10(t / t0)],    gamma ~ 0.01 .. 0.02,            (C2)

which one element per decade of t (tau = 0.1, 1, 10 s, equal gains) follows between the
shortest and the longest time constant. For e held over a period T, (C1) is solved exactly:

    c_i(T) = g_i e + (c_i(0) - g_i e) exp(-T / tau_i)                           (C3)
    mean of c_i over T = g_i e + (c_i(0) - g_i e) (tau_i / T) (1 - exp(-T / tau_i))   (C4)

The mechanics take (C4), the creep's exact mean over the period, as held (its change within a
1 ms period is below T / tau = 1 % of its distance to the target).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from piezo_control.numerics.jit import compiled

CREEP_ELEMENTS = 3


@dataclass(frozen=True)
class Creep:
    """The (C1) series: the gain g_i [V/V] and time constant tau_i [s] of each element.

    Parameters
    ----------
    gains : tuple of 3 float
        g_1..g_3 [V/V], >= 0.
    time_constants : tuple of 3 float
        tau_1..tau_3 [s], > 0.

    Raises
    ------
    ValueError
        Not three elements, a negative gain or a time constant <= 0.
    """

    gains: tuple[float, float, float]
    time_constants: tuple[float, float, float]  # [s]

    def __post_init__(self) -> None:
        if len(self.gains) != CREEP_ELEMENTS or len(self.time_constants) != CREEP_ELEMENTS:
            raise ValueError(f"creep has {CREEP_ELEMENTS} elements: gains and time_constants")
        if not all(g >= 0.0 for g in self.gains):
            raise ValueError(f"creep gains must be >= 0, got {self.gains}")
        if not all(tau > 0.0 for tau in self.time_constants):
            raise ValueError(f"creep time constants must be > 0, got {self.time_constants}")

    @property
    def settled_gain(self) -> float:
        """e_c / e once the creep has settled: 1 + sum g_i."""
        return 1.0 + sum(self.gains)


#: No creep: every gain 0 (a model without creep reaches the compiled code so).
NO_CREEP = Creep((0.0, 0.0, 0.0), (1.0, 1.0, 1.0))


@compiled
def creep_element(gain: float, time_constant: float, c: float, drive: float,
                  period: float) -> tuple[float, float]:
    """(c_i after the period, the mean of c_i over it) for ``drive`` e [V] held, (C3)-(C4).

    Parameters
    ----------
    gain : float
        g_i [V/V].
    time_constant : float
        tau_i [s].
    c : float
        c_i at the period's start [V].
    drive : float
        The effective voltage e held over the period [V].
    period : float
        T [s].

    Returns
    -------
    c_end, c_mean : float
        c_i(T) of (C3) and its mean over the period of (C4) [V].
    """
    target = gain * drive
    decay = -math.expm1(-period / time_constant)  # 1 - exp(-T / tau), exact for small T / tau
    offset = c - target
    return target + offset * (1.0 - decay), target + offset * (time_constant / period) * decay
