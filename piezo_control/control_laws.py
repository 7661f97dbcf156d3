"""The control laws of the paper, Section III, as discrete-time laws run once per sample.

Conventions: x1 is the measured displacement [m] (from the sensor's zero), x2 its velocity
[m/s], u the command [V] the controller publishes. Everything here is plain Python: the ROS
controller node, the offline simulator and the analysis all run this code.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from piezo_control.parameters import CONTROLLER_PARAMS, Value, defaults, validated
from piezo_control.waveforms import ReferencePoint


def clamp(value: float, low: float, high: float) -> float:
    return low if value < low else high if value > high else value


def smoothed_sign(v: float, width: float) -> float:
    """sgn(v) of eq. (10), (15), (17); with width > 0 the boundary layer v/width saturated at 1."""
    if width > 0.0:
        return clamp(v / width, -1.0, 1.0)
    return float((v > 0.0) - (v < 0.0))


@dataclass
class PIState:
    integrator: float = 0.0  # the integral term's share of the output [V]


class PILaw:
    """u = kp e + ki integral(e), e = xm - x1, with conditional-integration anti-windup.

    The integrator holds volts (ki is applied before integrating), so a changed ki acts from the
    next sample without a bump. While the output is saturated the integrator only moves in the
    direction that leaves saturation, so it never winds up.
    """

    def __init__(self) -> None:
        self.state = PIState()

    def command(
        self, error: float, kp: float, ki: float, dt: float, low: float, high: float
    ) -> float:
        proportional = kp * error
        step = ki * error * dt
        unsaturated = proportional + self.state.integrator + step
        deeper = (unsaturated > high and step > 0.0) or (unsaturated < low and step < 0.0)
        if not deeper:
            self.state.integrator += step
        return clamp(proportional + self.state.integrator, low, high)

    def align(self, command: float, error: float, kp: float, ki: float, dt: float) -> None:
        """Bumpless transfer: make the next output, one step of dt later, equal ``command``
        for the same error (that step integrates ki e dt before it outputs)."""
        self.state.integrator = command - kp * error - ki * error * dt


@dataclass
class Estimates:
    """KE_hat [m/(s^2 V)] and theta_hat_0..3 of eq. (10), (16), (17)."""

    ke: float = 1.0
    theta0: float = 0.0
    theta1: float = 0.0
    theta2: float = 0.0
    theta3: float = 0.0


@dataclass
class AdaptiveTerms:
    """The signals of one adaptive step, kept for controller_state."""

    z1: float = 0.0
    z2: float = 0.0
    regressor: tuple[float, float, float, float] = field(default=(0.0, 0.0, 0.0, 0.0))


def regressor(
    reference: ReferencePoint, x1: float, x2: float, cfg: Mapping[str, Value]
) -> tuple[float, float, float, float]:
    """phi = (sgn x2, x1, x2, 1) of eq. (10), or with ``regressor = desired`` the same built
    from the reference (xm, xm'): the desired-compensation variant (Sadegh and Horowitz,
    1990), whose feedforward carries no measurement delay or noise."""
    width = float(cfg["sgn_width"])
    if cfg["regressor"] == "desired":
        return (smoothed_sign(reference.velocity, width), reference.position,
                reference.velocity, 1.0)
    return (smoothed_sign(x2, width), x1, x2, 1.0)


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
    projection of each theta_hat onto |theta_i| <= theta_bound * max(1, |theta_i_initial|).
    Adaptation pauses while the output is saturated: eq. (16) assumes the computed u is applied.
    """

    def __init__(self, initial: Estimates) -> None:
        self.estimates = Estimates(**vars(initial))
        self.terms = AdaptiveTerms()

    def command(
        self,
        reference: ReferencePoint,
        x1: float,
        x2: float,
        cfg: Mapping[str, Value],
        dt: float,
    ) -> float:
        k1, k2 = float(cfg["k1"]), float(cfg["k2"])
        z1 = x1 - reference.position
        z2 = x2 + k1 * z1 - reference.velocity
        phi = regressor(reference, x1, x2, cfg)
        est = self.estimates
        thetas = (est.theta0, est.theta1, est.theta2, est.theta3)
        numerator = (
            k1 * k1 * z1
            - k1 * z2
            + reference.acceleration
            - z1
            - k2 * z2
            + sum(t * p for t, p in zip(thetas, phi))
        )
        low, high = float(cfg["voltage_min"]), float(cfg["voltage_max"])
        unsaturated = numerator / est.ke
        u = clamp(unsaturated, low, high)
        self.terms = AdaptiveTerms(z1, z2, phi)
        if u == unsaturated and abs(z1) >= float(cfg["dead_zone"]):
            self._adapt(z2, u, phi, cfg, dt)
        return u

    def _adapt(
        self,
        z2: float,
        u: float,
        phi: tuple[float, float, float, float],
        cfg: Mapping[str, Value],
        dt: float,
    ) -> None:
        est = self.estimates
        est.ke = clamp(
            est.ke + float(cfg["beta_k"]) * z2 * u * dt, float(cfg["ke_min"]), float(cfg["ke_max"])
        )
        bound = float(cfg["theta_bound"])
        for i, phi_i in enumerate(phi):
            name = f"theta{i}"
            limit = bound * max(1.0, abs(float(cfg[f"theta{i}_initial"])))
            value = getattr(est, name) - float(cfg[f"beta_{i}"]) * z2 * phi_i * dt
            setattr(est, name, clamp(value, -limit, limit))

    def align(
        self,
        command: float,
        reference: ReferencePoint,
        x1: float,
        x2: float,
        cfg: Mapping[str, Value],
    ) -> None:
        """Bumpless transfer: theta3_hat (the lumped constant term) absorbs the difference."""
        self.estimates.theta3 = 0.0
        probe = dict(
            cfg,
            beta_k=0.0,
            beta_0=0.0,
            beta_1=0.0,
            beta_2=0.0,
            beta_3=0.0,
            voltage_min=-math.inf,
            voltage_max=math.inf,
        )
        without_constant = self.command(reference, x1, x2, probe, 0.0)
        self.estimates.theta3 = (command - without_constant) * self.estimates.ke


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
        self.previous: float | None = None
        self.velocity = 0.0

    def update(self, x1: float, dt: float, cutoff: float) -> float:
        if self.previous is not None and dt > 0.0:
            raw = (x1 - self.previous) / dt
            self.velocity += (1.0 - math.exp(-2.0 * math.pi * cutoff * dt)) * (raw - self.velocity)
        self.previous = x1
        return self.velocity


STATE_FIELDS = (
    "reference",
    "reference_velocity",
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

    def __init__(self, overrides: Mapping[str, Value] | None = None) -> None:
        cfg = defaults(CONTROLLER_PARAMS)
        cfg.update(validated(CONTROLLER_PARAMS, overrides or {}, allow_read_only=True))
        check_limits(cfg)
        self.config: dict[str, Value] = cfg
        self.reset()

    def reset(self) -> None:
        """Integrator to zero, estimates to their initial values, output to the safe 0 V."""
        self.pi = PILaw()
        self.adaptive = AdaptiveLaw(initial_estimates(self.config))
        self.velocity = VelocityEstimator()
        self.last_command = clamp(
            0.0, float(self.config["voltage_min"]), float(self.config["voltage_max"])
        )
        self.last_reference = ReferencePoint(0.0, 0.0, 0.0)
        self.last_x1 = 0.0

    def configure(self, changes: Mapping[str, Value]) -> None:
        """Apply a set of changes atomically; ValueError, with nothing changed, if any is bad."""
        clean = validated(CONTROLLER_PARAMS, changes)
        new = dict(self.config, **clean)
        check_limits(new)
        if new["mode"] != self.config["mode"]:
            self._align(new)
        self.config = new

    def _align(self, new: Mapping[str, Value]) -> None:
        """Seed the law being switched to so its first output equals the last one."""
        error = self.last_reference.position - self.last_x1
        if new["mode"] == "pi":
            self.pi.align(
                self.last_command, error, float(new["kp"]), float(new["ki"]), float(new["period"])
            )
        else:
            self.adaptive.align(
                self.last_command, self.last_reference, self.last_x1, self.velocity.velocity, new
            )

    def step(self, reference: ReferencePoint, x1: float, dt: float) -> float:
        cfg = self.config
        x2 = self.velocity.update(x1, dt, float(cfg["velocity_cutoff"]))
        low, high = float(cfg["voltage_min"]), float(cfg["voltage_max"])
        if cfg["mode"] == "pi":
            u = self.pi.command(
                reference.position - x1, float(cfg["kp"]), float(cfg["ki"]), dt, low, high
            )
        else:
            u = self.adaptive.command(reference, x1, x2, cfg, dt)
        if not math.isfinite(u):  # a degenerate estimate must never reach the amplifier
            u = self.last_command
        self.last_command = clamp(u, low, high)
        self.last_reference, self.last_x1 = reference, x1
        return self.last_command

    def state(self) -> dict[str, float]:
        """The named fields of controller_state, in STATE_FIELDS order."""
        est, terms = self.adaptive.estimates, self.adaptive.terms
        return dict(
            zip(
                STATE_FIELDS,
                (
                    self.last_reference.position,
                    self.last_reference.velocity,
                    self.last_x1,
                    self.velocity.velocity,
                    self.last_reference.position - self.last_x1,
                    self.last_command,
                    self.pi.state.integrator,
                    terms.z1,
                    terms.z2,
                    est.ke,
                    est.theta0,
                    est.theta1,
                    est.theta2,
                    est.theta3,
                    1.0 if self.config["mode"] == "adaptive" else 0.0,
                ),
            )
        )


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
