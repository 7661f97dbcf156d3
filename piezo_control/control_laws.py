"""The control laws of the paper, Section III, as discrete-time laws run once per sample.

Conventions: x1 is the measured displacement [m] (from the sensor's zero), x2 its velocity
[m/s], u the command [V] the controller publishes. Everything here is plain Python: the ROS
controller node, the offline simulator and the analysis all run this code.

The laws take an array namespace ``xp`` as piezo_sim.lugre does: ``SCALAR`` for the 1 kHz
loop, ``BATCH`` (numpy) for N loops at once (signals and states are then arrays of N values;
the configuration, gains included, is shared by the batch), so branches on signals are
written as ``xp.where``.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field, replace
from typing import Any

from piezo_control.parameters import CONTROLLER_PARAMS, Value, defaults, validated
from piezo_control.waveforms import ReferencePoint
from piezo_sim.lugre import SCALAR


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def smoothed_sign(v: Any, width: float, xp: Any = SCALAR) -> Any:
    """sgn(v) of eq. (10), (15), (17); with width > 0 the boundary layer v/width saturated at 1."""
    if width > 0.0:
        return xp.clip(v / width, -1.0, 1.0)
    return xp.sign(v)


@dataclass
class PIState:
    integrator: Any = 0.0  # the integral term's share of the output [V]


class PILaw:
    """u = kp e + ki integral(e), e = xm - x1, with conditional-integration anti-windup.

    The integrator holds volts (ki is applied before integrating), so a changed ki acts from the
    next sample without a bump. While the output is saturated the integrator only moves in the
    direction that leaves saturation, so it never winds up.
    """

    def __init__(self, xp: Any = SCALAR) -> None:
        self.state = PIState()
        self.xp = xp

    def command(
        self, error: Any, kp: float, ki: float, dt: float, low: float, high: float
    ) -> Any:
        proportional = kp * error
        step = ki * error * dt
        unsaturated = proportional + self.state.integrator + step
        deeper = ((unsaturated > high) & (step > 0.0)) | ((unsaturated < low) & (step < 0.0))
        self.state.integrator = self.state.integrator + self.xp.where(deeper, 0.0, step)
        return self.xp.clip(proportional + self.state.integrator, low, high)

    def align(self, command: float, error: float, kp: float, ki: float, dt: float) -> None:
        """Bumpless transfer: make the next output, one step of dt later, equal ``command``
        for the same error (that step integrates ki e dt before it outputs)."""
        self.state.integrator = command - kp * error - ki * error * dt


@dataclass
class Estimates:
    """KE_hat [m/(s^2 V)] and theta_hat_0..3 of eq. (10), (16), (17)."""

    ke: Any = 1.0
    theta0: Any = 0.0
    theta1: Any = 0.0
    theta2: Any = 0.0
    theta3: Any = 0.0


@dataclass
class AdaptiveTerms:
    """The signals of one adaptive step, kept for controller_state."""

    z1: Any = 0.0
    z2: Any = 0.0
    regressor: tuple[Any, Any, Any, Any] = field(default=(0.0, 0.0, 0.0, 0.0))


@dataclass(frozen=True)
class AdaptiveGains:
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
    betas: tuple[float, float, float, float]  # beta_0..3 of eq. (17)
    leakage: float  # [1/s]
    initials: tuple[float, float, float, float]  # theta_i_initial
    limits: tuple[float, float, float, float]  # the projection bounds, theta_limit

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


def _four(values: Iterable[float]) -> tuple[float, float, float, float]:
    a, b, c, d = values
    return a, b, c, d


def regressor(
    reference: ReferencePoint, x1: Any, x2: Any, gains: AdaptiveGains, xp: Any = SCALAR
) -> tuple[Any, Any, Any, Any]:
    """phi = (sgn x2, x1, x2, 1) of eq. (10), or with ``regressor = desired`` the same built
    from the reference (xm, xm'): the desired-compensation variant (Sadegh and Horowitz,
    1990), whose feedforward carries no measurement delay or noise."""
    if gains.desired_regressor:
        return (smoothed_sign(reference.velocity, gains.sgn_width, xp), reference.position,
                reference.velocity, 1.0)
    return (smoothed_sign(x2, gains.sgn_width, xp), x1, x2, 1.0)


class AdaptiveLaw:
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
    """

    def __init__(self, initial: Estimates, xp: Any = SCALAR) -> None:
        self.estimates = Estimates(**vars(initial))
        self.terms = AdaptiveTerms()
        self.xp = xp

    def command(
        self, reference: ReferencePoint, x1: Any, x2: Any, gains: AdaptiveGains, dt: float
    ) -> Any:
        k1 = gains.k1
        z1 = x1 - reference.position  # (11)
        z2 = x2 + k1 * z1 - reference.velocity  # (12)
        phi = regressor(reference, x1, x2, gains, self.xp)
        est = self.estimates
        # (15) with its like terms collected: (k1^2 - 1) z1 - (k1 + k2) z2 + xm'' + theta . phi
        numerator = ((k1 * k1 - 1.0) * z1 - (k1 + gains.k2) * z2 + reference.acceleration
                     + est.theta0 * phi[0] + est.theta1 * phi[1] + est.theta2 * phi[2]
                     + est.theta3 * phi[3])
        unsaturated = numerator / est.ke
        u = self.xp.clip(unsaturated, gains.voltage_min, gains.voltage_max)
        self.terms = AdaptiveTerms(z1, z2, phi)
        adapting = u == unsaturated
        if gains.dead_zone > 0.0:  # |z1| >= 0 always holds: no dead zone, nothing to compare
            adapting = adapting & (abs(z1) >= gains.dead_zone)
        self._adapt(z2, u, phi, gains, dt, adapting)
        return u

    def _adapt(
        self,
        z2: Any,
        u: Any,
        phi: tuple[Any, Any, Any, Any],
        gains: AdaptiveGains,
        dt: float,
        adapting: Any,
    ) -> None:
        """One forward-Euler step of eq. (16), (17) where ``adapting``; elsewhere no change.

        An estimate with no adaptation rate (and no leakage) stays as it is: it lies within
        its bound already (:meth:`project`), so its step would change nothing."""
        est, where, clip = self.estimates, self.xp.where, self.xp.clip
        z2_dt = z2 * dt
        if gains.beta_k != 0.0:
            ke = clip(est.ke + gains.beta_k * (z2_dt * u), gains.ke_min, gains.ke_max)
            est.ke = where(adapting, ke, est.ke)
        leak_dt = gains.leakage * dt
        thetas = (est.theta0, est.theta1, est.theta2, est.theta3)
        est.theta0, est.theta1, est.theta2, est.theta3 = (
            old if beta == 0.0 and leak_dt == 0.0 else where(adapting, clip(
                # eq. (17), plus the leakage (sigma-modification) towards the initial estimate
                # that keeps a noisy or unmodelled z2 from walking the estimate away
                old - z2_dt * (beta * phi_i) - leak_dt * (old - initial), -limit, limit), old)
            for old, phi_i, beta, initial, limit
            in zip(thetas, phi, gains.betas, gains.initials, gains.limits))

    def project(self, gains: AdaptiveGains) -> None:
        """Clamp each estimate into its bound: bounds hold from the moment they are set."""
        est, clip = self.estimates, self.xp.clip
        est.ke = clip(est.ke, gains.ke_min, gains.ke_max)
        est.theta0, est.theta1, est.theta2, est.theta3 = (
            clip(theta, -limit, limit) for theta, limit
            in zip((est.theta0, est.theta1, est.theta2, est.theta3), gains.limits))

    def align(
        self,
        command: float,
        reference: ReferencePoint,
        x1: float,
        x2: float,
        gains: AdaptiveGains,
    ) -> None:
        """Bumpless transfer: theta3_hat (the lumped constant term) absorbs the difference,
        as far as its projection bound allows (an estimate never leaves its bound)."""
        self.estimates.theta3 = 0.0
        probe = replace(gains, beta_k=0.0, betas=(0.0, 0.0, 0.0, 0.0), leakage=0.0,
                        voltage_min=-math.inf, voltage_max=math.inf)
        without_constant = self.command(reference, x1, x2, probe, 0.0)
        limit = gains.limits[3]
        self.estimates.theta3 = clamp((command - without_constant) * self.estimates.ke,
                                      -limit, limit)


def theta_limit(cfg: Mapping[str, Value], i: int) -> float:
    """Projection bound of theta_i_hat: theta_bound * max(1, |theta_i_initial|)."""
    return float(cfg["theta_bound"]) * max(1.0, abs(float(cfg[f"theta{i}_initial"])))


def initial_estimates(cfg: Mapping[str, Value]) -> Estimates:
    return Estimates(
        ke=float(cfg["ke_initial"]),
        **{f"theta{i}": float(cfg[f"theta{i}_initial"]) for i in range(4)},
    )


class VelocityEstimator:
    """x2 from displacement samples: backward difference through a first-order low-pass."""

    def __init__(self) -> None:
        self.reset()

    def reset(self) -> None:
        self.previous: Any = None
        self.velocity: Any = 0.0

    def update(self, x1: Any, dt: float, cutoff: float) -> Any:
        if self.previous is not None and dt > 0.0:
            raw = (x1 - self.previous) / dt
            gain = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
            self.velocity = self.velocity + gain * (raw - self.velocity)
        self.previous = x1
        return self.velocity


STATE_FIELDS = (
    "reference",
    "reference_velocity",
    "reference_acceleration",
    "displacement",
    "velocity",
    "error",
    "command",
    "integrator",
    "z1",
    "z2",
    "ke_hat",
    "theta0_hat",
    "theta1_hat",
    "theta2_hat",
    "theta3_hat",
    "adaptive",
)


class Controller:
    """PI or adaptive, switched live without a bump, with validated atomic parameter changes.

    ``step`` computes one command per displacement sample; the output is always finite and
    inside [voltage_min, voltage_max].
    """

    def __init__(self, overrides: Mapping[str, Value] | None = None, xp: Any = SCALAR) -> None:
        cfg = defaults(CONTROLLER_PARAMS)
        cfg.update(validated(CONTROLLER_PARAMS, overrides or {}, allow_read_only=True))
        check_limits(cfg)
        self.xp = xp  # BATCH: the laws run batches (see piezo_control.simulation.simulate_batch)
        self._take(cfg, AdaptiveGains.from_config(cfg))
        self.reset()

    def _take(self, cfg: dict[str, Value], gains: AdaptiveGains) -> None:
        """Make ``cfg`` the configuration, with the values the laws read every sample."""
        self.config = cfg
        self.gains = gains
        self.adaptive_mode = cfg["mode"] == "adaptive"
        self.pi_gains = float(cfg["kp"]), float(cfg["ki"])
        self.voltage_limits = gains.voltage_min, gains.voltage_max
        self.velocity_cutoff = float(cfg["velocity_cutoff"])

    def reset(self) -> None:
        """Integrator to zero, estimates to their initial values, output to the safe 0 V."""
        self.pi = PILaw(self.xp)
        self.adaptive = AdaptiveLaw(initial_estimates(self.config), self.xp)
        self.velocity = VelocityEstimator()
        self.last_command = clamp(0.0, *self.voltage_limits)
        self.last_reference = ReferencePoint(0.0, 0.0, 0.0)
        self.last_x1 = 0.0

    def configure(self, changes: Mapping[str, Value]) -> None:
        """Apply a set of changes atomically; ValueError, with nothing changed, if any is bad.
        Changed projection bounds clamp the estimates at once."""
        clean = validated(CONTROLLER_PARAMS, changes)
        new = dict(self.config, **clean)
        check_limits(new)
        gains = AdaptiveGains.from_config(new)
        self.adaptive.project(gains)
        if new["mode"] != self.config["mode"]:
            self._align(new, gains)
        self._take(new, gains)

    def _align(self, new: Mapping[str, Value], gains: AdaptiveGains) -> None:
        """Seed the law being switched to so its first output equals the last one (unless the
        seed would not be finite: then the law starts from its state as it is)."""
        saved = self._saved()
        error = self.last_reference.position - self.last_x1
        if new["mode"] == "pi":
            self.pi.align(
                self.last_command, error, float(new["kp"]), float(new["ki"]), float(new["period"])
            )
        else:
            self.adaptive.align(
                self.last_command, self.last_reference, self.last_x1, self.velocity.velocity, gains
            )
        if not self._finite_state():
            self._restore(saved)

    def resume_from(self, command: float, reference: ReferencePoint, x1: float) -> None:
        """After an outage of the input (a watchdog hold at ``command``): restart the velocity
        estimate at x1, so no difference is taken across the gap, and seed the current law as
        in a mode switch, so its next output for (reference, x1) equals ``command``. Nothing
        was integrated while no samples came, so nothing is wound up."""
        self.velocity.reset()
        self.velocity.update(x1, 0.0, self.velocity_cutoff)
        self.last_command, self.last_reference, self.last_x1 = command, reference, x1
        self._align(self.config, self.gains)

    def _saved(self) -> tuple[Any, ...]:
        """What a step changes, to undo it: velocity filter, integrator, terms, estimates."""
        est = self.adaptive.estimates
        return (self.velocity.previous, self.velocity.velocity, self.pi.state.integrator,
                self.adaptive.terms, est.ke, est.theta0, est.theta1, est.theta2, est.theta3)

    def _finite_state(self) -> bool:
        terms, est = self.adaptive.terms, self.adaptive.estimates
        return all(map(math.isfinite, (self.velocity.velocity, self.pi.state.integrator,
                                       terms.z1, terms.z2, est.ke, est.theta0, est.theta1,
                                       est.theta2, est.theta3)))

    def _restore(self, saved: tuple[Any, ...]) -> None:
        est = self.adaptive.estimates
        (self.velocity.previous, self.velocity.velocity, self.pi.state.integrator,
         self.adaptive.terms, est.ke, est.theta0, est.theta1, est.theta2, est.theta3) = saved

    def step(self, reference: ReferencePoint, x1: float, dt: float) -> float:
        """One command from one sample. An unusable sample (a non-finite value, dt < 0), or one
        whose step would leave a non-finite state (an overflow, 0 * inf), holds the last command
        and changes nothing: one bad value must not poison the filter or the estimates."""
        finite = math.isfinite
        if not (dt >= 0.0 and finite(x1) and finite(dt) and finite(reference.position)
                and finite(reference.velocity) and finite(reference.acceleration)):
            return self.last_command
        saved = self._saved()
        u = self._law_command(reference, x1, dt)
        if not (finite(u) and self._finite_state()):
            self._restore(saved)  # a degenerate step must never reach the amplifier
            return self.last_command
        self.last_command = clamp(u, *self.voltage_limits)
        self.last_reference, self.last_x1 = reference, x1
        return self.last_command

    def _law_command(self, reference: ReferencePoint, x1: Any, dt: float) -> Any:
        """The velocity estimate's update and the current law's command, unchecked."""
        x2 = self.velocity.update(x1, dt, self.velocity_cutoff)
        if self.adaptive_mode:
            return self.adaptive.command(reference, x1, x2, self.gains, dt)
        return self.pi.command(reference.position - x1, *self.pi_gains, dt, *self.voltage_limits)

    def step_batch(self, reference: ReferencePoint, x1: Any, dt: float) -> Any:
        """``step`` for a batch (``xp`` = BATCH, x1 an array of N samples): a loop whose command
        is not finite holds its last command; mode switches and resets stay per batch."""
        u = self._law_command(reference, x1, dt)
        u = self.xp.where(self.xp.isfinite(u), u, self.last_command)
        self.last_command = self.xp.clip(u, *self.voltage_limits)
        self.last_reference, self.last_x1 = reference, x1
        return self.last_command

    def state_values(self) -> tuple[Any, ...]:
        """The fields of controller_state, in STATE_FIELDS order."""
        est, terms, reference = self.adaptive.estimates, self.adaptive.terms, self.last_reference
        return (
            reference.position,
            reference.velocity,
            reference.acceleration,
            self.last_x1,
            self.velocity.velocity,
            reference.position - self.last_x1,
            self.last_command,
            self.pi.state.integrator,
            terms.z1,
            terms.z2,
            est.ke,
            est.theta0,
            est.theta1,
            est.theta2,
            est.theta3,
            1.0 if self.adaptive_mode else 0.0,
        )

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
