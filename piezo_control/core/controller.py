"""The controller: one command per displacement sample from the law ``mode`` names, its state
carried from sample to sample, and its configuration (the laws' and the common parameters).

The step is compiled (:mod:`piezo_sim.jit`) on floats and named tuples: the configuration as
:class:`ControlGains`, the state as :class:`ControllerState`, one step as
:func:`controller_step`. :class:`Controller` holds both, as float arrays, for the controller
runtime (:mod:`piezo_control.core.controller_runtime`); the offline loop (:mod:`.simulation`)
runs the same step on the same values.

To add a law: a module in :mod:`piezo_control.core.laws` with its Config and compiled command,
then here its :class:`Mode`, its section of :class:`ControllerConfig` (its parameters join the
table), its gains in :class:`ControlGains` and :func:`gains_of`, its branch in
:func:`controller_step` and :meth:`Controller._align`, and any state of its own in
:class:`ControllerState` and :func:`state_of` / :func:`store`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from enum import StrEnum
from typing import Any, NamedTuple

import numpy as np

from piezo_control.core.interface import JOINT, STATE_FIELDS
from piezo_control.core.laws.adaptive import (
    AdaptiveConfig,
    AdaptiveGains,
    AdaptiveTerms,
    Estimates,
    adaptive_align,
    adaptive_command,
    project,
)
from piezo_control.core.laws.pi import PIConfig, PIGains, pi_align, pi_command
from piezo_control.core.parameters import Config, parameter, section, table
from piezo_control.core.waveforms import ReferencePoint, extrapolated
from piezo_sim.jit import compiled
from piezo_sim.signal_chain import clamp


class Mode(StrEnum):
    """The control law (parameter ``mode``)."""

    PI = "pi"
    ADAPTIVE = "adaptive"

    @property
    def index(self) -> int:
        """Its number in the compiled step (ControlGains.mode)."""
        return list(Mode).index(self)


_ADAPTIVE = Mode.ADAPTIVE.index  # a global: numba compiles it in as a constant


@dataclass(frozen=True)
class ControllerConfig(Config):
    """Every controller parameter, typed: the common ones and a section per law."""

    mode: Mode = parameter(Mode.PI, "", "control law: PI, or the adaptive law eq. (15)-(17)")
    pi: PIConfig = section(PIConfig)
    adaptive: AdaptiveConfig = section(AdaptiveConfig)
    velocity_cutoff: float = parameter(
        200.0, "Hz", "low-pass corner of the velocity estimate x2 from displacement differences",
        0.1, 1e5)
    period: float = parameter(0.001, "s", "nominal sample period, used when stamps are missing"
                              " or jump", 1e-6, 1.0, read_only=True)
    displacement_timeout: float = parameter(
        0.1, "s", "watchdog: no displacement for this long and the controller holds 0 V (WARN)",
        1e-3, 60.0, read_only=True)
    # By default the px300 amplifier's 0..150 V: +/-7.5 V of command around its 75 V offset.
    voltage_min: float = parameter(-7.5, "V", "lowest command ever published", -1e4, 1e4,
                                   read_only=True)
    voltage_max: float = parameter(7.5, "V", "highest command ever published", -1e4, 1e4,
                                   read_only=True)
    joint: str = parameter(JOINT, "", "the joint whose displacement and reference are taken, and"
                           " controller_state's frame_id", read_only=True)

    def __post_init__(self) -> None:
        if not self.voltage_min < self.voltage_max:
            raise ValueError(f"voltage_min ({self.voltage_min}) must be below voltage_max"
                             f" ({self.voltage_max})")

    @property
    def safe_output(self) -> float:
        """What the controller holds when it cannot act: 0 V, or the nearest limit."""
        return clamp(0.0, self.voltage_min, self.voltage_max)


CONTROLLER_PARAMS = table(ControllerConfig)


class ControlGains(NamedTuple):
    """Everything a step reads of the configuration (:func:`control_gains` makes it)."""

    mode: int  # Mode.index
    velocity_cutoff: float  # [Hz]
    voltage_min: float  # [V]
    voltage_max: float  # [V]
    pi: PIGains
    adaptive: AdaptiveGains


def control_gains(config: ControllerConfig) -> ControlGains:
    low, high = config.voltage_min, config.voltage_max
    return ControlGains(config.mode.index, config.velocity_cutoff, low, high, config.pi.gains(),
                        config.adaptive.gains(low, high))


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
def filtered_velocity(velocity: float, previous: float, x1: float, dt: float,
                      cutoff: float) -> float:
    """x2 from displacement samples: the backward difference through a first-order low-pass
    of ``cutoff`` [Hz], one step of dt from ``velocity``."""
    raw = (x1 - previous) / dt
    gain = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    return velocity + gain * (raw - velocity)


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
    """One command (the new state's ``command``) from one sample: the velocity estimate, the
    law of ``g.mode``, then the output path to the clamp into the limits.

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
    low, high = g.voltage_min, g.voltage_max
    if g.mode == _ADAPTIVE:
        u, terms, estimates = adaptive_command(estimates, reference, x1, velocity, g.adaptive, dt)
    else:
        u, integrator = pi_command(integrator, reference.position - x1, g.pi.kp, g.pi.ki, dt, low,
                                   high)
    # the output path: what acts on the law's command before the limits goes here
    command = clamp(u, low, high)
    new = ControllerState(True, velocity, integrator, terms, estimates, command, reference, x1)
    if not (math.isfinite(u) and finite_state(new)):
        return s
    return new


@compiled
def state_values(g: ControlGains, s: ControllerState) -> tuple[float, ...]:
    """The fields of controller_state, in STATE_FIELDS order."""
    est, terms, reference = s.estimates, s.terms, s.reference
    return (reference.position, reference.velocity, reference.acceleration, s.x1, s.velocity,
            reference.position - s.x1, s.command, s.integrator, terms.z1, terms.z2, est.ke,
            est.theta0, est.theta1, est.theta2, est.theta3, 1.0 if g.mode == _ADAPTIVE else 0.0)


# Controller's entry points. numba unboxes an array in one step and a tuple element by
# element, so Controller keeps the gains and the state as float arrays, and these functions name
# their elements again inside (test_core_control checks that each layout round-trips).

def gains_array(config: ControllerConfig) -> np.ndarray:
    """control_gains(config) as the float array :func:`gains_of` reads: its fields in order,
    nested tuples flattened, bools and ints as floats."""
    def flat(value: Any) -> list[float]:
        return [x for item in value for x in flat(item)] if isinstance(value, tuple) else [
            float(value)]
    return np.array(flat(control_gains(config)))


@compiled
def gains_of(b: np.ndarray) -> ControlGains:
    return ControlGains(
        int(b[0]), b[1], b[2], b[3], PIGains(b[4], b[5]),
        AdaptiveGains(b[6], b[7], b[8], b[9] != 0.0, b[10], b[11], b[12], b[13], b[14], b[15],
                      (b[16], b[17], b[18], b[19]), b[20], (b[21], b[22], b[23], b[24]),
                      (b[25], b[26], b[27], b[28])))


STATE_SIZE = 19  # the floats of a ControllerState


@compiled
def state_of(a: np.ndarray) -> ControllerState:
    return ControllerState(
        a[0] != 0.0, a[1], a[2], AdaptiveTerms(a[3], a[4], (a[5], a[6], a[7], a[8])),
        Estimates(a[9], a[10], a[11], a[12], a[13]), a[14], ReferencePoint(a[15], a[16], a[17]),
        a[18])


@compiled
def store(s: ControllerState, a: np.ndarray) -> None:
    """Write ``s`` into ``a`` in the layout :func:`state_of` reads."""
    t, e, r = s.terms, s.estimates, s.reference
    a[0], a[1], a[2] = 1.0 if s.started else 0.0, s.velocity, s.integrator
    a[3], a[4] = t.z1, t.z2
    a[5], a[6], a[7], a[8] = t.regressor
    a[9], a[10], a[11], a[12], a[13] = e.ke, e.theta0, e.theta1, e.theta2, e.theta3
    a[14], a[15], a[16], a[17], a[18] = s.command, r.position, r.velocity, r.acceleration, s.x1


@compiled
def array_step(b: np.ndarray, a: np.ndarray, position: float, velocity: float,
               acceleration: float, ahead: float, x1: float, dt: float) -> tuple[float, ...]:
    """:func:`controller_step` on the arrays (``a`` becomes the new state), the reference
    (xm, xm', xm'') first advanced by ``ahead`` seconds; the new state's controller_state
    values."""
    gains = gains_of(b)
    point = ReferencePoint(position, velocity, acceleration)
    if ahead != 0.0:
        point = extrapolated(point, ahead)
    new = controller_step(gains, state_of(a), point, x1, dt)
    store(new, a)
    return state_values(gains, new)


@compiled
def array_state_values(b: np.ndarray, a: np.ndarray) -> tuple[float, ...]:
    return state_values(gains_of(b), state_of(a))


COMMAND = STATE_FIELDS.index("command")


class Controller:
    """The law of ``config.mode``, switched live without a bump, with validated atomic
    parameter changes.

    ``step`` computes one command per displacement sample; the output is always finite and
    inside [voltage_min, voltage_max]. ``gains`` and ``loop`` are what :func:`controller_step`
    takes, for a caller that runs many steps at once (piezo_control.core.simulation).
    """

    def __init__(self, config: ControllerConfig | Mapping[str, Any] | None = None) -> None:
        """``config``, or a mapping of parameter values over the defaults (read-only ones
        allowed, as at launch); ValueError if any is bad."""
        self.config = (config if isinstance(config, ControllerConfig)
                       else ControllerConfig.of(config))
        self._gains = gains_array(self.config)  # array_step's form of the configuration
        self._state = np.zeros(STATE_SIZE)
        self.reset()
        self._compile()

    @property
    def gains(self) -> ControlGains:
        return control_gains(self.config)

    @property
    def loop(self) -> ControllerState:
        return state_of(self._state)

    @loop.setter
    def loop(self, state: ControllerState) -> None:
        store(state, self._state)
        self._values = array_state_values(self._gains, self._state)

    def _compile(self) -> None:
        """Compile (or load from numba's cache) now whatever a sample, a parameter change, a
        mode switch or a resume will call, with the types they call it with: a first call in
        the loop would stall the controller for the load or the compile, samples lost
        meanwhile. Nothing changes: a step with dt < 0 runs the whole function's code and
        holds; the rest is discarded."""
        s, config = self.loop, self.config
        law = config.adaptive.gains(config.voltage_min, config.voltage_max)
        array_step(self._gains, self._state.copy(), 0.0, 0.0, 0.0, 1e-3, 0.0, -1.0)
        adaptive_align(s.estimates, s.command, s.reference, s.x1, s.velocity, law)
        integrator = pi_align(s.command, 0.0, config.pi.kp, config.pi.ki, config.period)
        finite_state(s._replace(estimates=project(s.estimates, law), integrator=integrator))
        extrapolated(s.reference, 0.0)

    def reset(self) -> None:
        """Integrator to zero, estimates to their initial values, output to the safe 0 V."""
        self.loop = ControllerState(False, 0.0, 0.0, AdaptiveTerms(),
                                    self.config.adaptive.initial_estimates(),
                                    self.config.safe_output, ReferencePoint(0.0, 0.0, 0.0), 0.0)

    def configure(self, changes: Mapping[str, Any]) -> None:
        """Apply a set of changes atomically; ValueError, with nothing changed, if any is bad.
        Changed projection bounds clamp the estimates at once."""
        new = self.config.with_changes(changes)
        law = new.adaptive.gains(new.voltage_min, new.voltage_max)
        old_mode, self.config, self._gains = self.config.mode, new, gains_array(new)
        self.loop = self.loop._replace(estimates=project(self.loop.estimates, law))
        if new.mode != old_mode:
            self._align()

    def _align(self) -> None:
        """Seed the law of the configuration so its first output equals the last one (unless
        the seed would not be finite: then the law starts from its state as it is)."""
        s, config = self.loop, self.config
        if config.mode is Mode.PI:
            seeded = s._replace(integrator=pi_align(
                s.command, s.reference.position - s.x1, config.pi.kp, config.pi.ki,
                config.period))
        else:
            law = config.adaptive.gains(config.voltage_min, config.voltage_max)
            terms, estimates = adaptive_align(s.estimates, s.command, s.reference, s.x1,
                                              s.velocity, law)
            seeded = s._replace(terms=terms, estimates=estimates)
        if finite_state(seeded):
            self.loop = seeded

    def resume_from(self, command: float, reference: tuple[float, float, float],
                    x1: float) -> None:
        """After an outage of the input (a watchdog hold at ``command``): restart the velocity
        estimate at x1, so no difference is taken across the gap, and seed the current law as
        in a mode switch, so its next output for (reference, x1) equals ``command``. Nothing
        was integrated while no samples came, so nothing is wound up."""
        self.loop = self.loop._replace(  # floats, the state's types
            started=True, velocity=0.0, command=float(command),
            reference=ReferencePoint(*map(float, reference)), x1=float(x1))
        self._align()

    def step(self, reference: tuple[float, float, float], x1: float, dt: float,
             ahead: float = 0.0) -> float:
        """One command from one sample (see :func:`controller_step`), the reference advanced
        by ``ahead`` seconds first."""
        self._values = array_step(self._gains, self._state, reference[0], reference[1],
                                  reference[2], ahead, x1, dt)
        return self._values[COMMAND]

    def state_values(self) -> tuple[float, ...]:
        """The fields of controller_state, in STATE_FIELDS order."""
        return self._values

    def state(self) -> dict[str, float]:
        """The named fields of controller_state, in STATE_FIELDS order."""
        return dict(zip(STATE_FIELDS, self._values))
