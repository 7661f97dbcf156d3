"""The control laws of the paper, Section III, as discrete-time laws run once per sample.

Conventions: x1 is the measured displacement [m] (from the sensor's zero), x2 its velocity
[m/s], u the command [V] the controller publishes. The laws are compiled scalar functions
(:mod:`piezo_sim.jit`) on floats and tuples: the gains as :class:`ControlGains`, the state as
:class:`ControllerState`, one step as :func:`controller_step`. The ROS controller node (through
:class:`Controller`), the offline simulator and the batch all run these functions.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from typing import NamedTuple

from piezo_control.core.interface import STATE_FIELDS
from piezo_control.core.parameters import CONTROLLER_PARAMS, Value, defaults, validated
from piezo_control.core.waveforms import ReferencePoint
from piezo_sim.jit import compiled
from piezo_sim.signal_chain import clamp

Four = tuple[float, float, float, float]


@compiled
def smoothed_sign(v: float, width: float) -> float:
    """sgn(v) of eq. (10), (15), (17); with width > 0 the boundary layer v/width saturated at 1."""
    if width > 0.0:
        return clamp(v / width, -1.0, 1.0)
    return 1.0 if v > 0.0 else -1.0 if v < 0.0 else 0.0


@compiled
def pi_command(
    integrator: float, error: float, kp: float, ki: float, dt: float, low: float, high: float
) -> tuple[float, float]:
    """(u, integrator): u = kp e + ki integral(e), e = xm - x1, with conditional-integration
    anti-windup.

    The integrator holds volts (ki is applied before integrating), so a changed ki acts from the
    next sample without a bump. While the output is saturated the integrator only moves in the
    direction that leaves saturation, so it never winds up.
    """
    proportional = kp * error
    step = ki * error * dt
    unsaturated = proportional + integrator + step
    deeper = (unsaturated > high and step > 0.0) or (unsaturated < low and step < 0.0)
    integrator = integrator + (0.0 if deeper else step)
    return clamp(proportional + integrator, low, high), integrator


@compiled
def pi_align(command: float, error: float, kp: float, ki: float, dt: float) -> float:
    """Bumpless transfer: the integrator that makes the next output, one step of dt later,
    equal ``command`` for the same error (that step integrates ki e dt before it outputs)."""
    return command - kp * error - ki * error * dt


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


class AdaptiveGains(NamedTuple):
    """The adaptive law's parameters as it reads them every sample: taken from the parameter
    mapping once per change of it (:meth:`from_config`), not once per sample."""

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
    limits: Four  # the projection bounds, theta_limit

    @classmethod
    def from_config(cls, cfg: Mapping[str, Value]) -> AdaptiveGains:
        return cls(
            k1=float(cfg["k1"]),
            k2=float(cfg["k2"]),
            sgn_width=float(cfg["sgn_width"]),
            desired_regressor=cfg["regressor"] == "desired",
            voltage_min=float(cfg["voltage_min"]),
            voltage_max=float(cfg["voltage_max"]),
            dead_zone=float(cfg["dead_zone"]),
            beta_k=float(cfg["beta_k"]),
            ke_min=float(cfg["ke_min"]),
            ke_max=float(cfg["ke_max"]),
            betas=_four(float(cfg[f"beta_{i}"]) for i in range(4)),
            leakage=float(cfg["leakage"]),
            initials=_four(float(cfg[f"theta{i}_initial"]) for i in range(4)),
            limits=_four(theta_limit(cfg, i) for i in range(4)),
        )


def _four(values: Iterable[float]) -> Four:
    a, b, c, d = values
    return a, b, c, d


@compiled
def regressor(reference: ReferencePoint, x1: float, x2: float, gains: AdaptiveGains) -> Four:
    """phi = (sgn x2, x1, x2, 1) of eq. (10), or with ``regressor = desired`` the same built
    from the reference (xm, xm'): the desired-compensation variant (Sadegh and Horowitz,
    1990), whose feedforward carries no measurement delay or noise."""
    if gains.desired_regressor:
        return (smoothed_sign(reference.velocity, gains.sgn_width), reference.position,
                reference.velocity, 1.0)
    return smoothed_sign(x2, gains.sgn_width), x1, x2, 1.0


@compiled
def adaptive_command(
    est: Estimates, reference: ReferencePoint, x1: float, x2: float, gains: AdaptiveGains,
    dt: float,
) -> tuple[float, AdaptiveTerms, Estimates]:
    """Adaptive displacement control, control law eq. (15), adaptation eq. (16)-(17):
    (u, its terms, the estimates after the step).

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


def adaptive_align(
    est: Estimates, command: float, reference: ReferencePoint, x1: float, x2: float,
    gains: AdaptiveGains,
) -> tuple[AdaptiveTerms, Estimates]:
    """Bumpless transfer: theta3_hat (the lumped constant term) absorbs the difference between
    ``command`` and the law's output, as far as its projection bound allows (an estimate never
    leaves its bound). Returns the terms of that output and the seeded estimates."""
    est = est._replace(theta3=0.0)
    probe = gains._replace(beta_k=0.0, betas=(0.0, 0.0, 0.0, 0.0), leakage=0.0,
                           voltage_min=-math.inf, voltage_max=math.inf)
    without_constant, terms, _ = adaptive_command(est, reference, x1, x2, probe, 0.0)
    limit = gains.limits[3]
    return terms, est._replace(theta3=clamp((command - without_constant) * est.ke, -limit, limit))


def theta_limit(cfg: Mapping[str, Value], i: int) -> float:
    """Projection bound of theta_i_hat: theta_bound * max(1, |theta_i_initial|)."""
    return float(cfg["theta_bound"]) * max(1.0, abs(float(cfg[f"theta{i}_initial"])))


def initial_estimates(cfg: Mapping[str, Value]) -> Estimates:
    return Estimates(
        ke=float(cfg["ke_initial"]),
        **{f"theta{i}": float(cfg[f"theta{i}_initial"]) for i in range(4)},
    )


@compiled
def filtered_velocity(velocity: float, previous: float, x1: float, dt: float,
                      cutoff: float) -> float:
    """x2 from displacement samples: the backward difference through a first-order low-pass
    of ``cutoff`` [Hz], one step of dt from ``velocity``."""
    raw = (x1 - previous) / dt
    gain = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    return velocity + gain * (raw - velocity)


class ControlGains(NamedTuple):
    """Everything a step reads of the configuration (:meth:`Controller.configure` makes it)."""

    adaptive_mode: bool
    kp: float  # [V/m]
    ki: float  # [V/(m s)]
    velocity_cutoff: float  # [Hz]
    law: AdaptiveGains  # the adaptive law's, and the voltage limits both laws share


class ControllerState(NamedTuple):
    """What the controller carries from one sample to the next."""

    started: bool  # a sample came since the reset: the velocity filter has x1 to difference
    velocity: float  # x2, the filtered velocity estimate [m/s]
    integrator: float  # PI's integral term's share of the output [V]
    terms: AdaptiveTerms
    estimates: Estimates
    command: float  # the last command [V]
    reference: ReferencePoint  # of the last accepted sample
    x1: float  # the last accepted displacement sample [m]


@compiled
def finite_state(s: ControllerState) -> bool:
    est = s.estimates
    return (math.isfinite(s.velocity) and math.isfinite(s.integrator)
            and math.isfinite(s.terms.z1) and math.isfinite(s.terms.z2)
            and math.isfinite(est.ke) and math.isfinite(est.theta0)
            and math.isfinite(est.theta1) and math.isfinite(est.theta2)
            and math.isfinite(est.theta3))


@compiled
def controller_step(
    g: ControlGains, s: ControllerState, reference: ReferencePoint, x1: float, dt: float
) -> ControllerState:
    """One command (the new state's ``command``) from one sample, PI or adaptive.

    An unusable sample (a non-finite value, dt < 0), or one whose step would leave a non-finite
    state (an overflow, 0 * inf), holds the last command and changes nothing: one bad value must
    not poison the filter or the estimates, and a degenerate step must never reach the amplifier.
    """
    if not (dt >= 0.0 and math.isfinite(x1) and math.isfinite(dt)
            and math.isfinite(reference.position) and math.isfinite(reference.velocity)
            and math.isfinite(reference.acceleration)):
        return s
    velocity = s.velocity
    if s.started and dt > 0.0:
        velocity = filtered_velocity(velocity, s.x1, x1, dt, g.velocity_cutoff)
    integrator, terms, estimates = s.integrator, s.terms, s.estimates
    low, high = g.law.voltage_min, g.law.voltage_max
    if g.adaptive_mode:
        u, terms, estimates = adaptive_command(estimates, reference, x1, velocity, g.law, dt)
    else:
        u, integrator = pi_command(integrator, reference.position - x1, g.kp, g.ki, dt, low, high)
    new = ControllerState(True, velocity, integrator, terms, estimates, clamp(u, low, high),
                          reference, x1)
    if not (math.isfinite(u) and finite_state(new)):
        return s
    return new


@compiled
def state_values(adaptive_mode: bool, s: ControllerState) -> tuple[float, ...]:
    """The fields of controller_state, in STATE_FIELDS order."""
    est, terms, reference = s.estimates, s.terms, s.reference
    return (reference.position, reference.velocity, reference.acceleration, s.x1, s.velocity,
            reference.position - s.x1, s.command, s.integrator, terms.z1, terms.z2, est.ke,
            est.theta0, est.theta1, est.theta2, est.theta3, 1.0 if adaptive_mode else 0.0)


# Controller's entry points. numba takes plain tuples from Python and gives them back in a
# fraction of a named tuple's time (gains and state of a step: about 1 us against 18 us), so
# Controller keeps gains and state as plain tuples of the same structure, and these functions
# name them again inside.

@compiled
def unpacked(s: tuple) -> ControllerState:
    """The ControllerState of its plain-tuple form (:func:`packed`)."""
    started, velocity, integrator, terms, estimates, command, reference, x1 = s
    return ControllerState(started, velocity, integrator, AdaptiveTerms(*terms),
                           Estimates(*estimates), command, ReferencePoint(*reference), x1)


@compiled
def packed(s: ControllerState) -> tuple:
    """The plain-tuple form of a ControllerState: the same fields, nested the same way."""
    t, e, r = s.terms, s.estimates, s.reference
    return (s.started, s.velocity, s.integrator, (t.z1, t.z2, t.regressor),
            (e.ke, e.theta0, e.theta1, e.theta2, e.theta3), s.command,
            (r.position, r.velocity, r.acceleration), s.x1)


@compiled
def packed_step(g: tuple, s: tuple, reference: tuple[float, float, float], x1: float,
                dt: float) -> tuple:
    """:func:`controller_step` on plain tuples: ``g`` is ControlGains' fields with the
    AdaptiveGains as a plain tuple, ``s`` :func:`packed` state."""
    gains = ControlGains(g[0], g[1], g[2], g[3], AdaptiveGains(*g[4]))
    # floats whatever number types came: the state keeps one type, step after step
    point = ReferencePoint(float(reference[0]), float(reference[1]), float(reference[2]))
    return packed(controller_step(gains, unpacked(s), point, float(x1), float(dt)))


@compiled
def packed_state_values(adaptive_mode: bool, s: tuple) -> tuple[float, ...]:
    """:func:`state_values` of :func:`packed` state."""
    return state_values(adaptive_mode, unpacked(s))


class Controller:
    """PI or adaptive, switched live without a bump, with validated atomic parameter changes.

    ``step`` computes one command per displacement sample; the output is always finite and
    inside [voltage_min, voltage_max]. ``gains`` and ``loop`` are what :func:`controller_step`
    takes, for a caller that runs many steps at once (piezo_control.core.simulation).
    """

    @property
    def loop(self) -> ControllerState:
        return unpacked(self._loop)

    @loop.setter
    def loop(self, state: ControllerState) -> None:
        self._loop = packed(state)

    def __init__(self, overrides: Mapping[str, Value] | None = None) -> None:
        cfg = defaults(CONTROLLER_PARAMS)
        cfg.update(validated(CONTROLLER_PARAMS, overrides or {}, allow_read_only=True))
        check_limits(cfg)
        self._take(cfg, AdaptiveGains.from_config(cfg))
        self.reset()
        self._compile()

    def _compile(self) -> None:
        """Compile (or load from numba's cache) now whatever a sample, a parameter change, a
        mode switch or a resume will call, with the types they call it with: a first call in
        the loop stalls the controller for the load (the first switch to adaptive took 14 ms
        with the cache, samples lost meanwhile) or for the compile (seconds). Nothing changes:
        a step with dt < 0 runs the whole function's code and holds; the rest is discarded."""
        s, law, cfg = self.loop, self.gains.law, self.config
        packed_step(self._gains, self._loop, (0.0, 0.0, 0.0), 0.0, -1.0)
        self.state_values()
        adaptive_align(s.estimates, s.command, s.reference, s.x1, s.velocity, law)
        integrator = pi_align(s.command, 0.0, float(cfg["kp"]), float(cfg["ki"]),
                              float(cfg["period"]))
        finite_state(s._replace(estimates=project(s.estimates, law), integrator=integrator))

    def _take(self, cfg: dict[str, Value], law: AdaptiveGains) -> None:
        """Make ``cfg`` the configuration, with the values the laws read every sample."""
        self.config = cfg
        self.gains = ControlGains(cfg["mode"] == "adaptive", float(cfg["kp"]), float(cfg["ki"]),
                                  float(cfg["velocity_cutoff"]), law)
        self._gains = (*self.gains[:4], tuple(law))  # packed_step's form

    def reset(self) -> None:
        """Integrator to zero, estimates to their initial values, output to the safe 0 V."""
        law = self.gains.law
        self.loop = ControllerState(False, 0.0, 0.0, AdaptiveTerms(),
                                    initial_estimates(self.config),
                                    clamp(0.0, law.voltage_min, law.voltage_max),
                                    ReferencePoint(0.0, 0.0, 0.0), 0.0)

    def configure(self, changes: Mapping[str, Value]) -> None:
        """Apply a set of changes atomically; ValueError, with nothing changed, if any is bad.
        Changed projection bounds clamp the estimates at once."""
        clean = validated(CONTROLLER_PARAMS, changes)
        new = dict(self.config, **clean)
        check_limits(new)
        law = AdaptiveGains.from_config(new)
        self.loop = self.loop._replace(estimates=project(self.loop.estimates, law))
        if new["mode"] != self.config["mode"]:
            self._align(new, law)
        self._take(new, law)

    def _align(self, new: Mapping[str, Value], law: AdaptiveGains) -> None:
        """Seed the law being switched to so its first output equals the last one (unless the
        seed would not be finite: then the law starts from its state as it is)."""
        s = self.loop
        if new["mode"] == "pi":
            seeded = s._replace(integrator=pi_align(
                s.command, s.reference.position - s.x1, float(new["kp"]), float(new["ki"]),
                float(new["period"])))
        else:
            terms, estimates = adaptive_align(s.estimates, s.command, s.reference, s.x1,
                                              s.velocity, law)
            seeded = s._replace(terms=terms, estimates=estimates)
        if finite_state(seeded):
            self.loop = seeded

    def resume_from(self, command: float, reference: ReferencePoint, x1: float) -> None:
        """After an outage of the input (a watchdog hold at ``command``): restart the velocity
        estimate at x1, so no difference is taken across the gap, and seed the current law as
        in a mode switch, so its next output for (reference, x1) equals ``command``. Nothing
        was integrated while no samples came, so nothing is wound up."""
        self.loop = self.loop._replace(  # floats, the state's types
            started=True, velocity=0.0, command=float(command),
            reference=ReferencePoint(*map(float, reference)), x1=float(x1))
        self._align(self.config, self.gains.law)

    def step(self, reference: ReferencePoint, x1: float, dt: float) -> float:
        """One command from one sample (see :func:`controller_step`)."""
        self._loop = packed_step(self._gains, self._loop, tuple(reference), x1, dt)
        return self._loop[5]  # the command

    def state_values(self) -> tuple[float, ...]:
        """The fields of controller_state, in STATE_FIELDS order."""
        return packed_state_values(self.gains.adaptive_mode, self._loop)

    def state(self) -> dict[str, float]:
        """The named fields of controller_state, in STATE_FIELDS order."""
        return dict(zip(STATE_FIELDS, self.state_values()))


def check_limits(cfg: Mapping[str, Value]) -> None:
    if not float(cfg["voltage_min"]) < float(cfg["voltage_max"]):
        raise ValueError(
            f"voltage_min ({cfg['voltage_min']}) must be below voltage_max ({cfg['voltage_max']})"
        )
    if not float(cfg["ke_min"]) <= float(cfg["ke_initial"]) <= float(cfg["ke_max"]):
        raise ValueError(
            f"ke_initial ({cfg['ke_initial']}) must lie in [ke_min, ke_max]"
            f" = [{cfg['ke_min']}, {cfg['ke_max']}]"
        )
    for i in range(4):  # else the first adaptation step would jump onto the bound
        if abs(float(cfg[f"theta{i}_initial"])) > theta_limit(cfg, i):
            raise ValueError(
                f"theta{i}_initial ({cfg[f'theta{i}_initial']}) must lie within its bound"
                f" theta_bound * max(1, |theta{i}_initial|) = {theta_limit(cfg, i)}"
            )
