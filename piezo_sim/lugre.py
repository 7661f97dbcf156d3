"""LuGre hysteretic friction and the stage's equation of motion, paper eq. (1)-(7).

State: displacement x [m], velocity v [m/s], bristle deflection z [m].

Every function here takes an array namespace ``xp`` (``math``-like for Python floats via
:data:`SCALAR`, or numpy arrays via :data:`BATCH`) so that one implementation serves the 1 kHz
scalar loop and the vectorised batch runs.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from types import SimpleNamespace
from typing import Any

import numpy as np

#: Array namespace for Python floats: the operations the equations use, at scalar speed.
SCALAR = SimpleNamespace(
    exp=math.exp,
    sign=lambda v: float((v > 0.0) - (v < 0.0)),
    floor=math.floor,
    clip=lambda v, low, high: min(max(v, low), high),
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

    def with_changes(self, **changes: float | None) -> LuGreParams:
        return replace(self, **changes)


def stribeck_h(p: LuGreParams, v: Any, xp: Any = SCALAR) -> Any:
    """h(v) [m] from the Stribeck curve, eq. (3): sigma0 h(v) = fc + (fs - fc) exp(-(v/vs)^2)."""
    r = v / p.stribeck_velocity
    return (p.coulomb_force + (p.stiction_force - p.coulomb_force) * xp.exp(-r * r)) / p.sigma0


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


def derivatives(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, xp: Any = SCALAR
) -> tuple[Any, Any, Any]:
    """(dx/dt, dv/dt, dz/dt) of eq. (5)-(7) with the spring: m v' = K_E u - F_H - k x - F_L."""
    accel = (
        p.force_per_volt * volts - friction_force(p, v, z, xp) - p.stiffness * x - load
    ) / p.mass
    return v, accel, bristle_rate(p, v, z, xp)


def frozen_terms(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, xp: Any = SCALAR
) -> tuple[Any, Any, Any, Any]:
    """What a backward-Euler step from (x, v, z) freezes, whatever its length: a = |v|/h(v),
    sigma1(v), the explicit force K_E u - F_L - k x and the bristle's (sigma0 - sigma1 a) z."""
    a = abs(v) / stribeck_h(p, v, xp)
    damping = bristle_damping(p, v, xp)
    return a, damping, p.force_per_volt * volts - load - p.stiffness * x, (
        p.sigma0 - damping * a) * z


def implicit_step(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, dt: float, xp: Any = SCALAR,
    frozen: tuple[Any, Any, Any, Any] | None = None,
) -> tuple[Any, Any, Any]:
    """One backward-Euler step of eq. (1), (2), (5), |v|/h(v) and sigma1(v) frozen at its start.

    Frozen coefficients make the implicit system linear, so it is solved in closed form:
    with a = |v0|/h(v0) and p = 1/(1 + a dt), the bristle update is z1 = p (z0 + dt v1) and

        v1 = [m v0/dt + K_E u - F_L - k x0 - (sigma0 - sigma1 a) p z0]
             / [m/dt + k dt + (sigma0 dt + sigma1) p + sigma2].

    The step is L-stable, so the stiff bristle (time constant h/|v| down to 0.2 ms) and the
    stiff presliding ring never make it blow up, whatever dt. ``frozen`` passes
    :func:`frozen_terms` of this start state when the caller has them already (steps of
    several lengths from one state share them).
    """
    a, damping, drive, pull = (
        frozen_terms(p, x, v, z, volts, load, xp) if frozen is None else frozen)
    shrink = 1.0 / (1.0 + a * dt)
    mass_rate = p.mass / dt
    v1 = (mass_rate * v + drive - pull * shrink) / (
        mass_rate + p.stiffness * dt + (p.sigma0 * dt + damping) * shrink + p.sigma2)
    return x + dt * v1, v1, shrink * (z + dt * v1)
