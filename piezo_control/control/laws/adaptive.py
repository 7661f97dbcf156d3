"""The adaptive displacement control of Shieh et al. (2006): control law eq. (15), adaptation
eq. (16)-(17), with the projections, dead zone and leakage a discrete law needs."""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

from piezo_control.control.laws.law import Law, LawConfig, LawSetting
from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.numerics.packing import replacing
from piezo_control.params.config import parameter
from piezo_control.params.spec import BIG
from piezo_control.references.waveforms import ReferencePoint

Four = tuple[float, float, float, float]


class Regressor(StrEnum):
    """What phi of eq. (15), (17) is built from (parameter ``regressor``)."""

    MEASURED = "measured"  # x1, x2, as printed
    DESIRED = "desired"  # xm, xm': desired compensation (Sadegh and Horowitz, 1990)


@dataclass(frozen=True)
class AdaptiveConfig(LawConfig):
    """The adaptive law's parameters: eq. (15)-(17) and what a discrete law adds."""

    k1: float = parameter(11.0, "1/s", "adaptive law error gain k1, eq. (12), (15)", 1e-6, 1e6)
    k2: float = parameter(110.0, "1/s", "adaptive law error gain k2, eq. (15)", 1e-6, 1e6)
    beta_k: float = parameter(0.0, "1/(s^2 V^2)", "adaptation rate of KE_hat, eq. (16)", 0.0,
                              BIG)
    beta_0: float = parameter(0.0, "1/s^2", "adaptation rate of theta0_hat (friction), eq. (17)",
                              0.0, BIG)
    beta_1: float = parameter(0.0, "1/(m^2 s^2)",
                              "adaptation rate of theta1_hat (stiffness), eq. (17)", 0.0, BIG)
    beta_2: float = parameter(0.0, "1/m^2", "adaptation rate of theta2_hat (viscous), eq. (17)",
                              0.0, BIG)
    beta_3: float = parameter(0.0, "1/s^2", "adaptation rate of theta3_hat (load), eq. (17)", 0.0,
                              BIG)
    ke_initial: float = parameter(1.0, "m/(s^2 V)", "initial KE_hat = K_E/m per command volt",
                                  1e-12, BIG)
    theta0_initial: float = parameter(0.0, "m/s^2", "initial theta0_hat = sigma0 h / m", -BIG,
                                      BIG)
    theta1_initial: float = parameter(0.0, "1/s^2", "initial theta1_hat = k / m", -BIG, BIG)
    theta2_initial: float = parameter(0.0, "1/s", "initial theta2_hat = sigma2 / m", -BIG, BIG)
    theta3_initial: float = parameter(0.0, "m/s^2", "initial theta3_hat = F_L / m", -BIG, BIG)
    ke_min: float = parameter(1e-3, "m/(s^2 V)", "projection: KE_hat never falls below this",
                              1e-12, BIG)
    ke_max: float = parameter(1e9, "m/(s^2 V)", "projection: KE_hat never exceeds this", 1e-12,
                              BIG)
    theta_bound: float = parameter(
        1e9, "SI of each theta",
        "projection: |theta_i_hat| <= theta_bound * max(1, |theta_i_initial|)", 0.0, BIG)
    leakage: float = parameter(
        0.0, "1/s", "sigma-modification of eq. (17): theta_i_hat' -= leakage (theta_i_hat -"
        " theta_i_initial); 0 is the law as printed", 0.0, 1e3)
    regressor: Regressor = parameter(
        Regressor.MEASURED, "",
        "regressor of eq. (15), (17): measured (x1, x2, as printed) or desired (xm, xm')")
    sgn_width: float = parameter(
        0.0, "m/s", "sgn(x2) smoothing: x2/sgn_width saturated at +/-1; 0 is the pure sign", 0.0,
        1e3)
    dead_zone: float = parameter(0.0, "m", "no adaptation while |z1| is below this", 0.0, 1.0)

    def __post_init__(self) -> None:
        if not self.ke_min <= self.ke_initial <= self.ke_max:
            raise ValueError(f"ke_initial ({self.ke_initial}) must lie in [ke_min, ke_max]"
                             f" = [{self.ke_min}, {self.ke_max}]")
        for i, initial in enumerate(self.initials):  # else the first step jumps onto the bound
            if abs(initial) > self.limit(i):
                raise ValueError(
                    f"theta{i}_initial ({initial}) must lie within its bound"
                    f" theta_bound * max(1, |theta{i}_initial|) = {self.limit(i)}")

    @property
    def initials(self) -> Four:
        return self.theta0_initial, self.theta1_initial, self.theta2_initial, self.theta3_initial

    def limit(self, i: int) -> float:
        """Projection bound of theta_i_hat: theta_bound * max(1, |theta_i_initial|)."""
        return self.theta_bound * max(1.0, abs(self.initials[i]))

    def initial_estimates(self) -> Estimates:
        """KE_hat and theta_hat_0..3 as configured."""
        return Estimates(self.ke_initial, *self.initials)

    def initial_state(self) -> AdaptiveState:
        """No terms yet, the estimates as configured."""
        return AdaptiveState(AdaptiveTerms(), self.initial_estimates())

    @property
    def feedforward_spring(self) -> float:
        """The spring term eq. (15) feeds forward, theta1_initial / ke_initial [V/m]."""
        return self.theta1_initial / self.ke_initial

    def gains(self, setting: LawSetting) -> AdaptiveGains:
        """What the compiled law reads, made once per accepted set.

        Parameters
        ----------
        setting : LawSetting
            The output limits [V] the law saturates at; whether a feedforward carries the
            friction (then phi_0 is 0); kappa of eq. (L5), the factor on beta_k and beta_0..3.

        Returns
        -------
        AdaptiveGains
        """
        kappa = setting.adaptation
        return AdaptiveGains(
            self.k1, self.k2, self.sgn_width, self.regressor is Regressor.DESIRED,
            setting.voltage_min, setting.voltage_max, self.dead_zone, kappa * self.beta_k,
            self.ke_min, self.ke_max, (kappa * self.beta_0, kappa * self.beta_1,
                                       kappa * self.beta_2, kappa * self.beta_3),
            self.leakage, self.initials,
            (self.limit(0), self.limit(1), self.limit(2), self.limit(3)),
            not setting.friction_fed_forward)


class AdaptiveGains(NamedTuple):
    """What the compiled law reads of :class:`AdaptiveConfig`, made once per accepted set."""

    k1: float  # [1/s], eq. (12), (15)
    k2: float  # [1/s], eq. (15)
    sgn_width: float  # [m/s]
    desired_regressor: bool  # phi built from the reference instead of the measurement
    voltage_min: float  # [V]
    voltage_max: float  # [V]
    dead_zone: float  # [m]
    beta_k: float  # eq. (16)
    ke_min: float
    ke_max: float
    betas: Four  # beta_0..3 of eq. (17)
    leakage: float  # [1/s]
    initials: Four  # theta_i_initial
    limits: Four  # the projection bounds, AdaptiveConfig.limit
    friction_term: bool  # phi_0 = sgn; False: 0, the friction fed forward (control/feedforward.py)


class Estimates(NamedTuple):
    """KE_hat [m/(s^2 V)] and theta_hat_0..3 of eq. (10), (16), (17)."""

    ke: float = 1.0
    theta0: float = 0.0
    theta1: float = 0.0
    theta2: float = 0.0
    theta3: float = 0.0


class AdaptiveTerms(NamedTuple):
    """The signals of one adaptive step, kept for controller_state."""

    z1: float = 0.0
    z2: float = 0.0
    regressor: Four = (0.0, 0.0, 0.0, 0.0)


class AdaptiveState(NamedTuple):
    """What the adaptive law carries from sample to sample."""

    terms: AdaptiveTerms
    estimates: Estimates


@compiled
def smoothed_sign(v: float, width: float) -> float:
    """sgn(v) of eq. (10), (15), (17); with width > 0 the boundary layer v/width saturated at 1."""
    if width > 0.0:
        return clamp(v / width, -1.0, 1.0)
    return 1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0


@compiled
def regressor(reference: ReferencePoint, x1: float, x2: float, gains: AdaptiveGains) -> Four:
    """phi = (sgn x2, x1, x2, 1) of eq. (10), or with ``regressor = desired`` the same built
    from the reference (xm, xm'): the desired-compensation variant (Sadegh and Horowitz,
    1990), whose feedforward carries no measurement delay or noise. Without the law's
    friction term, phi_0 is 0."""
    velocity = reference.velocity if gains.desired_regressor else x2
    sign = smoothed_sign(velocity, gains.sgn_width) if gains.friction_term else 0.0
    if gains.desired_regressor:
        return sign, reference.position, reference.velocity, 1.0
    return sign, x1, x2, 1.0


@compiled
def adaptive_command(
    est: Estimates, reference: ReferencePoint, x1: float, x2: float, gains: AdaptiveGains,
    dt: float,
) -> tuple[float, AdaptiveTerms, Estimates]:
    """Adaptive displacement control, control law eq. (15), adaptation eq. (16)-(17).

    With z1 = x1 - xm (11) and z2 = x2 + k1 z1 - xm' (12), regressor
    phi = (sgn x2, x1, x2, 1):

        u = [k1^2 z1 - k1 z2 + xm'' - z1 - k2 z2 + theta_hat . phi] / KE_hat      (15)
        KE_hat'  =  beta_k z2 u                                                   (16)
        theta_i' = -beta_i z2 phi_i                                               (17)

    integrated by forward Euler over the sample period. What the paper leaves out and a discrete
    law needs, each a parameter: sgn smoothing (``sgn_width``), a dead zone on |z1|
    (``dead_zone``), projection of KE_hat onto [ke_min, ke_max] so it never reaches zero, and
    projection of each theta_hat onto |theta_i| <= theta_bound * max(1, |theta_i_initial|),
    and a leakage towards the initial estimates (sigma-modification, Ioannou and Kokotovic).
    Adaptation pauses while the output is saturated: eq. (16) assumes the computed u is applied.

    Parameters
    ----------
    est : Estimates
        KE_hat [m/(s^2 V)] and theta_hat_0..3 before the step.
    reference : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2].
    x1 : float
        The displacement [m].
    x2 : float
        Its velocity estimate [m/s].
    gains : AdaptiveGains
        The gains, with the output limits [V] the law saturates at.
    dt : float
        The sample period [s] the adaptation integrates over.

    Returns
    -------
    u : float
        The command [V], within the gains' limits.
    terms : AdaptiveTerms
        z1 [m], z2 [m/s] and phi of the step.
    estimates : Estimates
        After the step.
    """
    k1 = gains.k1
    z1 = x1 - reference.position  # (11)
    z2 = x2 + k1 * z1 - reference.velocity  # (12)
    phi = regressor(reference, x1, x2, gains)
    # (15) with its like terms collected: (k1^2 - 1) z1 - (k1 + k2) z2 + xm'' + theta . phi
    numerator = ((k1 * k1 - 1.0) * z1 - (k1 + gains.k2) * z2 + reference.acceleration
                 + est.theta0 * phi[0] + est.theta1 * phi[1] + est.theta2 * phi[2]
                 + est.theta3 * phi[3])
    unsaturated = numerator / est.ke
    u = clamp(unsaturated, gains.voltage_min, gains.voltage_max)
    adapting = u == unsaturated
    if gains.dead_zone > 0.0:  # |z1| >= 0 always holds: no dead zone, nothing to compare
        adapting = adapting and abs(z1) >= gains.dead_zone
    if adapting:
        est = adapt(est, z2, u, phi, gains, dt)
    return u, AdaptiveTerms(z1, z2, phi), est


@compiled
def theta_step(
    old: float, phi: float, beta: float, initial: float, limit: float, z2_dt: float,
    leak_dt: float,
) -> float:
    """theta_i_hat after one forward-Euler step of eq. (17), projected into its bound.

    An estimate with no adaptation rate (and no leakage) stays as it is: it lies within its
    bound already (:func:`project`), so its step would change nothing."""
    if beta == 0.0 and leak_dt == 0.0:
        return old
    # eq. (17), plus the leakage (sigma-modification) towards the initial estimate that keeps
    # a noisy or unmodelled z2 from walking the estimate away
    return clamp(old - z2_dt * (beta * phi) - leak_dt * (old - initial), -limit, limit)


@compiled
def adapt(est: Estimates, z2: float, u: float, phi: Four, gains: AdaptiveGains,
          dt: float) -> Estimates:
    """One forward-Euler step of eq. (16), (17), each estimate projected into its bound."""
    z2_dt = z2 * dt
    ke = est.ke
    if gains.beta_k != 0.0:
        ke = clamp(ke + gains.beta_k * (z2_dt * u), gains.ke_min, gains.ke_max)
    leak_dt = gains.leakage * dt
    b, initial, limit = gains.betas, gains.initials, gains.limits
    return Estimates(
        ke,
        theta_step(est.theta0, phi[0], b[0], initial[0], limit[0], z2_dt, leak_dt),
        theta_step(est.theta1, phi[1], b[1], initial[1], limit[1], z2_dt, leak_dt),
        theta_step(est.theta2, phi[2], b[2], initial[2], limit[2], z2_dt, leak_dt),
        theta_step(est.theta3, phi[3], b[3], initial[3], limit[3], z2_dt, leak_dt))


@compiled
def project(est: Estimates, gains: AdaptiveGains) -> Estimates:
    """Each estimate clamped into its bound: bounds hold from the moment they are set."""
    limit = gains.limits
    return Estimates(clamp(est.ke, gains.ke_min, gains.ke_max),
                     clamp(est.theta0, -limit[0], limit[0]), clamp(est.theta1, -limit[1], limit[1]),
                     clamp(est.theta2, -limit[2], limit[2]), clamp(est.theta3, -limit[3], limit[3]))


#: ``limited(g, low, high)``: the adaptive gains with the law's own output limits [V] replaced.
limited = replacing(AdaptiveGains, "voltage_min", "voltage_max")


def adaptive_align(
    est: Estimates, command: float, reference: ReferencePoint, x1: float, x2: float,
    gains: AdaptiveGains,
) -> tuple[AdaptiveTerms, Estimates]:
    """Bumpless transfer: theta3_hat (the lumped constant term) absorbs the difference between
    ``command`` and the law's output, as far as its projection bound allows (an estimate never
    leaves its bound).

    Parameters
    ----------
    est : Estimates
        The estimates as they are.
    command : float
        The output to continue from [V].
    reference : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2].
    x1, x2 : float
        The displacement [m] and its velocity estimate [m/s].
    gains : AdaptiveGains
        The gains.

    Returns
    -------
    terms : AdaptiveTerms
        Those of the seeded output.
    estimates : Estimates
        The seeded estimates.
    """
    est = est._replace(theta3=0.0)
    probe = gains._replace(beta_k=0.0, betas=(0.0, 0.0, 0.0, 0.0), leakage=0.0,
                           voltage_min=-math.inf, voltage_max=math.inf)
    without_constant, terms, _ = adaptive_command(est, reference, x1, x2, probe, 0.0)
    limit = gains.limits[3]
    return terms, est._replace(theta3=clamp((command - without_constant) * est.ke, -limit, limit))


@compiled
def adaptive_law(g: AdaptiveGains, s: AdaptiveState, reference: ReferencePoint, x1: float,
                 x2: float, low: float, high: float, dt: float) -> tuple[float, AdaptiveState]:
    """:func:`adaptive_command` in the form of :attr:`Law.command`, saturating at [low, high]."""
    u, terms, estimates = adaptive_command(s.estimates, reference, x1, x2, limited(g, low, high),
                                           dt)
    return u, AdaptiveState(terms, estimates)


def adaptive_law_align(g: AdaptiveGains, s: AdaptiveState, command: float,
                       reference: ReferencePoint, x1: float, x2: float,
                       dt: float) -> AdaptiveState:
    """:func:`adaptive_align` in the form of :attr:`Law.align` (dt unread)."""
    return AdaptiveState(*adaptive_align(s.estimates, command, reference, x1, x2, g))


def adaptive_conform(g: AdaptiveGains, s: AdaptiveState) -> AdaptiveState:
    """The estimates projected into the bounds of new gains (:func:`project`)."""
    return s._replace(estimates=project(s.estimates, g))


ADAPTIVE = Law("adaptive", "the adaptive law eq. (15)-(17)", AdaptiveConfig, AdaptiveGains,
               AdaptiveState, adaptive_law, adaptive_law_align, adaptive_conform)
