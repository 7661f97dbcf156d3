"""LuGre hysteretic friction and the stage's equation of motion, paper eq. (1)-(7), and the
L-stable step that integrates them. State: displacement x [m], velocity v [m/s], bristle z [m].

The equations are compiled scalar functions (:mod:`piezo_control.numerics.jit`) on
:class:`LuGreConstants`, the parameters as a tuple of floats with eq. (3)'s derived constants;
:class:`LuGreParams` validates the parameters and holds them as ``constants``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import NamedTuple

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.creep import Creep


class LuGreConstants(NamedTuple):
    """The parameters as the compiled equations read them (SI units, see LuGreParams).

    Parameters
    ----------
    sigma0, sigma1, sigma2, coulomb_force, stiction_force, stribeck_velocity : float
        As :class:`LuGreParams`'s.
    mass, force_per_volt, stiffness : float
        As :class:`LuGreParams`'s.
    damping_velocity : float
        vd [m/s]; 0: sigma1 constant.
    sliding_h : float
        fc / sigma0 [m], eq. (3).
    stiction_excess_h : float
        (fs - fc) / sigma0 [m].
    stribeck_exponent : float
        -1 / vs^2 [s^2/m^2].
    """

    sigma0: float
    sigma1: float
    sigma2: float
    coulomb_force: float
    stiction_force: float
    stribeck_velocity: float
    mass: float
    force_per_volt: float
    stiffness: float
    damping_velocity: float
    sliding_h: float
    stiction_excess_h: float
    stribeck_exponent: float


@compiled
def constants_of_row(row: np.ndarray) -> LuGreConstants:
    """LuGreConstants from its fields in order, as one row of an array (the plants of a batch
    are one array: numba takes it at once, where a list of tuples costs a compilation of the
    list's machinery in every process).

    Parameters
    ----------
    row : numpy.ndarray
        The 13 fields of LuGreConstants in order (SI units).

    Returns
    -------
    LuGreConstants
    """
    return LuGreConstants(row[0], row[1], row[2], row[3], row[4], row[5], row[6], row[7],
                          row[8], row[9], row[10], row[11], row[12])


@dataclass(frozen=True)
class LuGreParams:
    """Physical parameters of the stage, SI units.

    Parameters
    ----------
    sigma0 : float
        Bristle stiffness [N/m], > 0.
    sigma1 : float
        Bristle damping [N s/m], >= 0.
    sigma2 : float
        Viscous friction [N s/m], >= 0.
    coulomb_force : float
        fc [N], > 0.
    stiction_force : float
        fs [N], > 0.
    stribeck_velocity : float
        vs [m/s], > 0.
    mass : float
        m [kg], > 0.
    force_per_volt : float
        K_E [N/V].
    stiffness : float, optional
        k [N/m], >= 0: the piezo stack's restoring force k x (the paper's sigma3 x1 of
        eq. (9)); 0 by default, eq. (5) exactly.
    damping_velocity : float or None, optional
        vd [m/s], > 0: bristle damping sigma1 exp(-(v/vd)^2), which keeps the model passive;
        None by default: sigma1 constant, as in the paper.
    creep : Creep or None, optional
        (C1) of :mod:`.creep` on the actuator voltage; None by default.

    Attributes
    ----------
    constants : LuGreConstants
        The parameters with eq. (3)'s derived constants, as the compiled equations read them.

    Raises
    ------
    ValueError
        A parameter out of its range.
    """

    sigma0: float
    sigma1: float
    sigma2: float
    coulomb_force: float
    stiction_force: float
    stribeck_velocity: float
    mass: float
    force_per_volt: float
    stiffness: float = 0.0
    damping_velocity: float | None = None
    creep: Creep | None = None
    constants: LuGreConstants = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        for name in ("sigma0", "coulomb_force", "stiction_force", "stribeck_velocity", "mass"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name} must be > 0, got {getattr(self, name)}")
        for name in ("sigma1", "sigma2", "stiffness"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name} must be >= 0, got {getattr(self, name)}")
        if self.damping_velocity is not None and not self.damping_velocity > 0.0:
            raise ValueError(f"damping_velocity must be > 0 or None, got {self.damping_velocity}")
        vs = self.stribeck_velocity
        object.__setattr__(self, "constants", LuGreConstants(  # the dataclass is frozen
            float(self.sigma0), float(self.sigma1), float(self.sigma2),
            float(self.coulomb_force), float(self.stiction_force), float(vs), float(self.mass),
            float(self.force_per_volt), float(self.stiffness),
            0.0 if self.damping_velocity is None else float(self.damping_velocity),
            self.coulomb_force / self.sigma0,
            (self.stiction_force - self.coulomb_force) / self.sigma0,
            -1.0 / (vs * vs)))

    def with_changes(self, **changes: float | Creep | None) -> LuGreParams:
        """These parameters with ``changes`` (fields by name, SI units), validated again."""
        return replace(self, **changes)


@compiled
def stribeck_h(p: LuGreConstants, v: float) -> float:
    """h(v) [m] from the Stribeck curve, eq. (3): sigma0 h(v) = fc + (fs - fc) exp(-(v/vs)^2).

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    v : float
        Velocity [m/s].

    Returns
    -------
    float
        h(v) [m].
    """
    return p.sliding_h + p.stiction_excess_h * math.exp(p.stribeck_exponent * (v * v))


@compiled
def bristle_damping(p: LuGreConstants, v: float) -> float:
    """sigma1, or sigma1 exp(-(v/vd)^2) when the velocity-dependent damping is on [N s/m].

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    v : float
        Velocity [m/s].

    Returns
    -------
    float
        The bristle damping [N s/m].
    """
    if p.damping_velocity == 0.0:
        return p.sigma1
    r = v / p.damping_velocity
    return p.sigma1 * math.exp(-r * r)


@compiled
def bristle_rate(p: LuGreConstants, v: float, z: float) -> float:
    """dz/dt = v - |v| z / h(v), eq. (1).

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    v : float
        Velocity [m/s].
    z : float
        Bristle deflection [m].

    Returns
    -------
    float
        dz/dt [m/s].
    """
    return v - abs(v) * z / stribeck_h(p, v)


@compiled
def friction_force(p: LuGreConstants, v: float, z: float) -> float:
    """F_H = sigma0 z + sigma1 dz/dt + sigma2 v, eq. (2) (equal to eq. (4)).

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    v : float
        Velocity [m/s].
    z : float
        Bristle deflection [m].

    Returns
    -------
    float
        The friction force F_H [N].
    """
    return p.sigma0 * z + bristle_damping(p, v) * bristle_rate(p, v, z) + p.sigma2 * v


@compiled
def applied_force(p: LuGreConstants, volts: float, load: float) -> float:
    """K_E u - F_L [N]: the actuator's force less the load, eq. (5).

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    volts : float
        The actuator voltage u [V].
    load : float
        The external load F_L [N].

    Returns
    -------
    float
        [N].
    """
    return p.force_per_volt * volts - load


@compiled
def derivatives(
    p: LuGreConstants, x: float, v: float, z: float, volts: float, load: float
) -> tuple[float, float, float]:
    """(dx/dt, dv/dt, dz/dt) of eq. (5)-(7) with the spring: m v' = K_E u - F_H - k x - F_L.

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    x, v, z : float
        Displacement [m], velocity [m/s], bristle deflection [m].
    volts : float
        The actuator voltage u [V].
    load : float
        The external load F_L [N].

    Returns
    -------
    dx, dv, dz : float
        dx/dt [m/s], dv/dt [m/s^2], dz/dt [m/s].
    """
    accel = (applied_force(p, volts, load) - friction_force(p, v, z) - p.stiffness * x) / p.mass
    return v, accel, bristle_rate(p, v, z)


class StepConstants(NamedTuple):
    """What a backward-Euler step of length dt needs of the parameters, whatever its state.

    Parameters
    ----------
    dt : float
        The step [s].
    mass_rate : float
        m / dt [kg/s].
    resistance : float
        m / dt + k dt + sigma2 [N s/m].
    bristle_dt : float
        sigma0 dt [N s/m].
    """

    dt: float
    mass_rate: float
    resistance: float
    bristle_dt: float


@compiled
def step_constants(p: LuGreConstants, dt: float) -> StepConstants:
    """The :class:`StepConstants` of a step of dt [s] of the parameters ``p``."""
    mass_rate = p.mass / dt
    return StepConstants(dt, mass_rate, mass_rate + p.stiffness * dt + p.sigma2, p.sigma0 * dt)


@compiled
def frozen_terms(
    p: LuGreConstants, x: float, v: float, z: float, force: float
) -> tuple[float, float, float, float]:
    """What a backward-Euler step from (x, v, z) freezes, whatever its length.

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    x, v, z : float
        Displacement [m], velocity [m/s], bristle deflection [m] at the step's start.
    force : float
        K_E u - F_L [N], :func:`applied_force`.

    Returns
    -------
    a, damping, drive, pull : float
        |v|/h(v) [1/s], sigma1(v) [N s/m], K_E u - F_L - k x [N], (sigma0 - sigma1 a) z [N].
    """
    a = abs(v) / stribeck_h(p, v)
    damping = bristle_damping(p, v)
    return a, damping, force - p.stiffness * x, (p.sigma0 - damping * a) * z


@compiled
def frozen_step(
    constants: StepConstants, x: float, v: float, z: float,
    frozen: tuple[float, float, float, float],
) -> tuple[float, float, float]:
    """One backward-Euler step of eq. (1), (2), (5), |v|/h(v) and sigma1(v) frozen at its start.

    Frozen coefficients make the implicit system linear, so it is solved in closed form:
    with a = |v0|/h(v0) and p = 1/(1 + a dt), the bristle update is z1 = p (z0 + dt v1) and

        v1 = [m v0/dt + K_E u - F_L - k x0 - (sigma0 - sigma1 a) p z0]
             / [m/dt + k dt + (sigma0 dt + sigma1) p + sigma2].

    The step is L-stable, so the stiff bristle (time constant h/|v| down to 0.2 ms) and the
    stiff presliding ring never make it blow up, whatever dt.

    Parameters
    ----------
    constants : StepConstants
        Of dt.
    x, v, z : float
        Displacement [m], velocity [m/s], bristle deflection [m] at the start.
    frozen : tuple of 4 float
        :func:`frozen_terms` of (x, v, z), shared by steps of several lengths from it.

    Returns
    -------
    x, v, z : float
        After dt: [m], [m/s], [m].
    """
    dt, mass_rate, resistance, bristle_dt = constants
    a, damping, drive, pull = frozen
    shrink = 1.0 / (a * dt + 1.0)
    v1 = (mass_rate * v + drive - pull * shrink) / ((bristle_dt + damping) * shrink + resistance)
    travel = dt * v1
    return x + travel, v1, (z + travel) * shrink


@compiled
def implicit_step(
    p: LuGreConstants, x: float, v: float, z: float, volts: float, load: float, dt: float
) -> tuple[float, float, float]:
    """:func:`frozen_step` of dt from (x, v, z) under actuator ``volts`` and ``load`` [N].

    Parameters
    ----------
    p : LuGreConstants
        The parameters.
    x, v, z : float
        Displacement [m], velocity [m/s], bristle deflection [m] at the start.
    volts : float
        The actuator voltage u [V].
    load : float
        The external load F_L [N].
    dt : float
        The step [s].

    Returns
    -------
    x, v, z : float
        After dt: [m], [m/s], [m].
    """
    frozen = frozen_terms(p, x, v, z, applied_force(p, volts, load))
    return frozen_step(step_constants(p, dt), x, v, z, frozen)
