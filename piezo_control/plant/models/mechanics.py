"""The stage's first mode under a hysteresis operator (Bouc-Wen, Prandtl-Ishlinskii models).

The operator maps the actuator voltage u to an effective voltage e; the stage is one lightly
damped mode driven by it (Low & Guo 1995's structure, see piezo_control.plant.models.bouc_wen):

    m x'' + c x' + k x = K_E e - F_L                                            (M1)

For a force F = K_E e - F_L held over dt, (M1) is solved exactly: with x_eq = F / k,
d = x - x_eq, wn^2 = k / m, a = c / (2 m) (= zeta wn) and wd^2 = wn^2 - a^2 > 0,

    d(t) = exp(-a t) [d0 cos(wd t) + (v0 + a d0) sin(wd t) / wd]                (M2)
    v(t) = exp(-a t) [v0 cos(wd t) - (wn^2 d0 + a v0) sin(wd t) / wd]

so there is no integration error, whatever the period. m = 0 is the stage without its
resonance: quasi-static, x = F / k at once, v = 0.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from piezo_control.numerics.jit import compiled


@dataclass(frozen=True)
class Mechanics:
    """(M1)'s constants, SI units. Lightly damped: c < 2 sqrt(k m) when m > 0.

    Parameters
    ----------
    mass : float
        m [kg], >= 0; 0: quasi-static (no resonance).
    force_per_volt : float
        K_E [N/V], finite.
    stiffness : float
        k [N/m], > 0.
    damping : float
        c [N s/m], >= 0.

    Raises
    ------
    ValueError
        A value out of its range, or an overdamped mode.
    """

    mass: float  # m [kg]; 0: quasi-static (no resonance)
    force_per_volt: float  # K_E [N/V]
    stiffness: float  # k [N/m]
    damping: float  # c [N s/m]

    def __post_init__(self) -> None:
        if not self.mass >= 0.0:
            raise ValueError(f"mass must be >= 0, got {self.mass}")
        if not self.stiffness > 0.0:
            raise ValueError(f"stiffness must be > 0, got {self.stiffness}")
        if not self.damping >= 0.0:
            raise ValueError(f"damping must be >= 0, got {self.damping}")
        if not math.isfinite(self.force_per_volt):
            raise ValueError(f"force_per_volt must be finite, got {self.force_per_volt}")
        if self.mass > 0.0 and not self.damping < 2.0 * math.sqrt(self.stiffness * self.mass):
            raise ValueError("damping must leave the mode underdamped: c < 2 sqrt(k m)")

    @property
    def resonance(self) -> float:
        """The damped natural frequency wd / (2 pi) [Hz] (0 without the resonance)."""
        if self.mass == 0.0:
            return 0.0
        a = self.damping / (2.0 * self.mass)
        return math.sqrt(self.stiffness / self.mass - a * a) / (2.0 * math.pi)


@compiled
def mode_step(mass: float, stiffness: float, damping: float, x: float, v: float, force: float,
              dt: float) -> tuple[float, float]:
    """(x, v) after dt under ``force`` [N] held, the exact solution (M2) of (M1).

    Parameters
    ----------
    mass, stiffness, damping : float
        m [kg], k [N/m] and c [N s/m] of :class:`Mechanics`.
    x, v : float
        Displacement [m] and velocity [m/s] at the start.
    force : float
        K_E e - F_L held over dt [N].
    dt : float
        The step [s].

    Returns
    -------
    x, v : float
        Displacement [m] and velocity [m/s] after dt.
    """
    equilibrium = force / stiffness
    if mass == 0.0:
        return equilibrium, 0.0
    d = x - equilibrium
    a = damping / (2.0 * mass)
    natural_sq = stiffness / mass
    wd = math.sqrt(natural_sq - a * a)
    decay = math.exp(-a * dt)
    c, s = math.cos(wd * dt), math.sin(wd * dt) / wd
    return (equilibrium + decay * (d * c + (v + a * d) * s),
            decay * (v * c - (natural_sq * d + a * v) * s))
