"""LuGre hysteretic friction and the stage's equation of motion, paper eq. (1)-(7).

State: displacement x [m], velocity v [m/s], bristle deflection z [m].

Every function here takes an array namespace ``xp`` (``math``-like for Python floats via
:data:`SCALAR`, or numpy arrays via :data:`BATCH`) so that one implementation serves the 1 kHz
scalar loop and the vectorised batch runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from types import SimpleNamespace
from typing import Any, NamedTuple

import numpy as np

#: Array namespace for Python floats: the operations the equations use, at scalar speed.
SCALAR = SimpleNamespace(
    exp=math.exp,
    sign=lambda v: float((v > 0.0) - (v < 0.0)),
    floor=math.floor,
    clip=lambda v, low, high: low if v < low else high if v > high else v,  # NaN stays NaN
    where=lambda condition, a, b: a if condition else b,
    isfinite=math.isfinite,
)

#: Array namespace for batches of N values on numpy; clip as minimum/maximum, which numpy
#: runs several times faster than np.clip on arrays of a thousand values.
BATCH = SimpleNamespace(
    exp=np.exp,
    sign=np.sign,
    floor=np.floor,
    clip=lambda v, low, high: np.minimum(np.maximum(v, low), high),
    where=np.where,
    isfinite=np.isfinite,
)


def everywhere(condition: Any) -> bool:
    """True if a comparison holds: for a float, or for every element of an array of a batch."""
    return bool(condition.all()) if hasattr(condition, "all") else bool(condition)


@dataclass(frozen=True)
class LuGreParams:
    """Physical parameters of the stage, SI units.

    ``stiffness`` is the restoring force k x of the piezo stack (the paper's sigma3 x1 of
    eq. (9)); 0 gives eq. (5) exactly. ``damping_velocity`` (vd) makes the bristle damping
    velocity dependent, sigma1 exp(-(v/vd)^2), which keeps the model passive; ``None``
    keeps sigma1 constant as in the paper.
    """

    sigma0: float  # bristle stiffness [N/m]
    sigma1: float  # bristle damping [N s/m]
    sigma2: float  # viscous friction [N s/m]
    coulomb_force: float  # fc [N]
    stiction_force: float  # fs [N]
    stribeck_velocity: float  # vs [m/s]
    mass: float  # m [kg]
    force_per_volt: float  # K_E [N/V]
    stiffness: float = 0.0  # k [N/m]
    damping_velocity: float | None = None  # vd [m/s]
    # eq. (3)'s constants, derived in __post_init__: h(v) runs twice per sub-step, and on a
    # batch each operation saved is one numpy call less. (Not cached properties: writing to
    # the instance's __dict__ makes every attribute lookup on the hot path 3x slower.)
    sliding_h: Any = field(init=False, repr=False, compare=False)  # fc / sigma0 [m]
    stiction_excess_h: Any = field(init=False, repr=False, compare=False)  # (fs - fc)/sigma0 [m]
    stribeck_exponent: Any = field(init=False, repr=False, compare=False)  # -1/vs^2 [s^2/m^2]

    def __post_init__(self) -> None:
        # Fields may be numpy arrays (one value per loop of a batch run): checked elementwise.
        for name in ("sigma0", "coulomb_force", "stiction_force", "stribeck_velocity", "mass"):
            if not everywhere(getattr(self, name) > 0.0):
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("sigma1", "sigma2", "stiffness"):
            if not everywhere(getattr(self, name) >= 0.0):
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.damping_velocity is not None and not everywhere(self.damping_velocity > 0.0):
            raise ValueError(f"damping_velocity must be > 0 or None, got {self.damping_velocity}")
        derive = object.__setattr__  # the dataclass is frozen
        derive(self, "sliding_h", self.coulomb_force / self.sigma0)
        derive(self, "stiction_excess_h", (self.stiction_force - self.coulomb_force) / self.sigma0)
        derive(self, "stribeck_exponent", -1.0 / (self.stribeck_velocity * self.stribeck_velocity))

    def with_changes(self, **changes: float | None) -> LuGreParams:
        return replace(self, **changes)


def stribeck_h(p: LuGreParams, v: Any, xp: Any = SCALAR) -> Any:
    """h(v) [m] from the Stribeck curve, eq. (3): sigma0 h(v) = fc + (fs - fc) exp(-(v/vs)^2)."""
    return p.sliding_h + p.stiction_excess_h * xp.exp(p.stribeck_exponent * (v * v))


def bristle_damping(p: LuGreParams, v: Any, xp: Any = SCALAR) -> Any:
    """sigma1, or sigma1 exp(-(v/vd)^2) when the velocity-dependent damping is on [N s/m]."""
    if p.damping_velocity is None:
        return p.sigma1
    r = v / p.damping_velocity
    return p.sigma1 * xp.exp(-r * r)


def bristle_rate(p: LuGreParams, v: Any, z: Any, xp: Any = SCALAR) -> Any:
    """dz/dt = v - |v| z / h(v), eq. (1)."""
    return v - abs(v) * z / stribeck_h(p, v, xp)


def friction_force(p: LuGreParams, v: Any, z: Any, xp: Any = SCALAR) -> Any:
    """F_H = sigma0 z + sigma1 dz/dt + sigma2 v, eq. (2) (equal to eq. (4))."""
    return p.sigma0 * z + bristle_damping(p, v, xp) * bristle_rate(p, v, z, xp) + p.sigma2 * v


def applied_force(p: LuGreParams, volts: Any, load: Any) -> Any:
    """K_E u - F_L [N]: the actuator's force less the load, eq. (5)."""
    return p.force_per_volt * volts - load


def derivatives(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, xp: Any = SCALAR
) -> tuple[Any, Any, Any]:
    """(dx/dt, dv/dt, dz/dt) of eq. (5)-(7) with the spring: m v' = K_E u - F_H - k x - F_L."""
    accel = (applied_force(p, volts, load) - friction_force(p, v, z, xp) - p.stiffness * x) / p.mass
    return v, accel, bristle_rate(p, v, z, xp)


class StepConstants(NamedTuple):
    """What a backward-Euler step of length dt needs of the parameters, whatever its state:
    worked out once per sample period, not once per step."""

    dt: float  # [s]
    mass_rate: Any  # m / dt [kg/s]
    resistance: Any  # m / dt + k dt + sigma2 [N s/m]
    bristle_dt: Any  # sigma0 dt [N s/m]


def step_constants(p: LuGreParams, dt: float) -> StepConstants:
    mass_rate = p.mass / dt
    return StepConstants(dt, mass_rate, mass_rate + p.stiffness * dt + p.sigma2, p.sigma0 * dt)


def frozen_terms(
    p: LuGreParams, x: Any, v: Any, z: Any, force: Any, xp: Any = SCALAR
) -> tuple[Any, Any, Any, Any]:
    """What a backward-Euler step from (x, v, z) freezes, whatever its length: a = |v|/h(v),
    sigma1(v), the explicit force K_E u - F_L - k x (``force`` is :func:`applied_force`) and
    the bristle's (sigma0 - sigma1 a) z."""
    a = abs(v) / stribeck_h(p, v, xp)
    damping = bristle_damping(p, v, xp)
    return a, damping, force - p.stiffness * x, (p.sigma0 - damping * a) * z


def frozen_step(
    constants: StepConstants, x: Any, v: Any, z: Any, frozen: tuple[Any, Any, Any, Any]
) -> tuple[Any, Any, Any]:
    """One backward-Euler step of eq. (1), (2), (5), |v|/h(v) and sigma1(v) frozen at its start.

    Frozen coefficients make the implicit system linear, so it is solved in closed form:
    with a = |v0|/h(v0) and p = 1/(1 + a dt), the bristle update is z1 = p (z0 + dt v1) and

        v1 = [m v0/dt + K_E u - F_L - k x0 - (sigma0 - sigma1 a) p z0]
             / [m/dt + k dt + (sigma0 dt + sigma1) p + sigma2].

    The step is L-stable, so the stiff bristle (time constant h/|v| down to 0.2 ms) and the
    stiff presliding ring never make it blow up, whatever dt. ``frozen`` is
    :func:`frozen_terms` of the start state (steps of several lengths from one state share
    them), ``constants`` the :func:`step_constants` of dt.
    """
    dt, mass_rate, resistance, bristle_dt = constants
    a, damping, drive, pull = frozen
    # The augmented assignments work on fresh temporaries: on a batch each one spares numpy
    # a new buffer; on floats they are the plain operations, in the same order.
    shrink = a * dt
    shrink += 1.0
    shrink = 1.0 / shrink
    v1 = mass_rate * v
    v1 += drive
    v1 -= pull * shrink
    denominator = (bristle_dt + damping) * shrink
    denominator += resistance
    v1 /= denominator
    travel = dt * v1
    z1 = z + travel
    z1 *= shrink
    return x + travel, v1, z1


def implicit_step(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, dt: float, xp: Any = SCALAR
) -> tuple[Any, Any, Any]:
    """:func:`frozen_step` of dt from (x, v, z) under actuator ``volts`` and ``load`` [N]."""
    frozen = frozen_terms(p, x, v, z, applied_force(p, volts, load), xp)
    return frozen_step(step_constants(p, dt), x, v, z, frozen)
