"""The controller: one command per displacement sample from the law ``mode`` names, its state
carried from sample to sample, and its configuration (the laws' and the common parameters).

The step is compiled (:mod:`piezo_control.numerics.jit`) on floats and named tuples: the
configuration as :class:`ControlGains`, the state as :class:`ControllerState` (both in
:mod:`.controller_layout`), one step as :func:`~.controller_step.controller_step`.
:class:`Controller` holds both, as float arrays, for the controller runtime
(:mod:`.controller_runtime`); the offline loop
(:mod:`.simulation`) runs the same step on the same values.

To add a law: a module in :mod:`piezo_control.control.laws` with its Config and compiled command,
then its :class:`~.controller_step.Mode` and its branch in :func:`~.controller_step.command_step`,
here its section of :class:`ControllerConfig` (its parameters join the table) and its branch in
:meth:`Controller._align`, its gains in :class:`ControlGains` and :func:`gains_of`, and any state
of its own in :class:`ControllerState` and :func:`state_of` / :func:`store` (in
:mod:`.controller_layout`).

Around the law, each a section of the configuration and a module of its equations: learning of
a periodic reference's error (:mod:`.learning`, eq. (L1)-(L4): it shapes the law's reference
and keeps one period in the :class:`Controller`'s fixed-size memory), the hysteresis
feedforward inside the law's clamp (:mod:`.hysteresis`, eq. (H1)-(H4)) and the output
path's notch (:mod:`.notch`, eq. (N1)); after it, the forecast of the next commands
(:mod:`.forecast`, eq. (P1))."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from piezo_control.control.feedforward import FeedforwardConfig, feedforward_at, feedforward_step
from piezo_control.control.forecast import ForecastConfig
from piezo_control.control.laws.adaptive import (
    AdaptiveConfig,
    AdaptiveTerms,
    adaptive_align,
    project,
)
from piezo_control.control.laws.pi import PIConfig, pi_align
from piezo_control.control.layout import (
    STATE_SIZE,
    ControlGains,
    ControllerState,
    finite_state,
    gains_of,
    state_of,
    store,
)
from piezo_control.control.learning import (
    MEMORY_ROWS,
    MEMORY_SAMPLES,
    LearningConfig,
    LearningState,
    adaptation_while_learning,
    learning_gains,
    learning_offset,
    reference_key,
)
from piezo_control.control.notch import NotchConfig, notch_steady
from piezo_control.control.step import (
    Mode,
    controller_step,
    forecast_commands,
    state_values,
)
from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.params.interface import JOINT, STATE_FIELDS
from piezo_control.params.spec import Config, parameter, section, table
from piezo_control.references.waveforms import ReferencePoint, Waveform, extrapolated


@dataclass(frozen=True)
class ControllerConfig(Config):
    """Every controller parameter, typed: the common ones and a section per law."""

    mode: Mode = parameter(Mode.PI, "", "control law: PI, or the adaptive law eq. (15)-(17)")
    pi: PIConfig = section(PIConfig)
    adaptive: AdaptiveConfig = section(AdaptiveConfig)
    learning: LearningConfig = section(LearningConfig)
    feedforward: FeedforwardConfig = section(FeedforwardConfig)
    notch: NotchConfig = section(NotchConfig)
    forecast: ForecastConfig = section(ForecastConfig)
    velocity_cutoff: float = parameter(
        200.0, "Hz", "low-pass corner of the velocity estimate x2 from displacement differences",
        0.1, 1e5)
    period: float = parameter(0.001, "s", "nominal sample period, used when stamps are missing"
                              " or jump", 1e-6, 1.0, read_only=True)
    displacement_timeout: float = parameter(
        0.1, "s", "watchdog: no displacement for this long and the controller holds 0 V (WARN)",
        1e-3, 60.0, read_only=True)
    start_ramp: float = parameter(
        0.1, "s", "realtime: at a start, a resume and a first reference the law's reference joins"
        " it from the stage's position over this long (quintic); 0: at once", 0.0, 10.0)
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
        if self.learning.learning_period > MEMORY_SAMPLES * self.period:
            raise ValueError(f"learning_period ({self.learning.learning_period} s) must be at"
                             f" most {MEMORY_SAMPLES} periods ({MEMORY_SAMPLES * self.period} s)")
        if self.mode is Mode.PI and self.feedforward.carries_friction:
            raise ValueError("feedforward lugre needs mode adaptive (PI leaves the loop its"
                             " friction closes undamped); with mode pi use none or hysteresis")
        for name, frequency in (("learning_cutoff", self.learning.learning_cutoff),
                                ("notch_frequency", self.notch.notch_frequency)):
            if frequency >= 0.5 / self.period:
                raise ValueError(f"{name} ({frequency} Hz) must be below the Nyquist frequency"
                                 f" 1/(2 period) = {0.5 / self.period} Hz")

    @property
    def safe_output(self) -> float:
        """What the controller holds when it cannot act: 0 V, or the nearest limit."""
        return clamp(0.0, self.voltage_min, self.voltage_max)


CONTROLLER_PARAMS = table(ControllerConfig)


def control_gains(config: ControllerConfig, reference_period: float = 0.0,
                  reference_key: float = 0.0) -> ControlGains:
    """The step's gains, for a reference of that period [s] (0: not periodic) and shape key."""
    low, high = config.voltage_min, config.voltage_max
    law = config.adaptive
    spring = law.theta1_initial / law.ke_initial if config.mode is Mode.ADAPTIVE else 0.0
    learning = learning_gains(config.learning, config.period, reference_period, reference_key)
    friction_term = not config.feedforward.carries_friction
    adaptive = adaptation_while_learning(law.gains(low, high, friction_term),
                                         config.learning.learning_adaptation, learning)
    return ControlGains(config.mode.index, config.velocity_cutoff, low, high, config.pi.gains(),
                        adaptive, learning, config.feedforward.gains(spring),
                        config.notch.coefficients(config.period))


# Controller's entry points, on the float arrays of :mod:`.controller_layout`.

def gains_array(config: ControllerConfig, reference_period: float = 0.0,
                reference_key: float = 0.0) -> np.ndarray:
    """control_gains(config, ...) as the float array :func:`gains_of` reads: its fields in order,
    nested tuples flattened, bools and ints as floats."""
    values: list[float] = []

    def flatten(value: tuple) -> None:
        for item in value:
            flatten(item) if isinstance(item, tuple) else values.append(float(item))

    flatten(control_gains(config, reference_period, reference_key))
    return np.array(values)


@compiled
def array_step(b: np.ndarray, a: np.ndarray, memory: np.ndarray, position: float,
               velocity: float, acceleration: float, ahead: float, x1: float,
               dt: float) -> tuple[float, ...]:
    """:func:`controller_step` on the arrays (``a`` becomes the new state), the reference
    (xm, xm', xm'') first advanced by ``ahead`` seconds; the new state's controller_state
    values."""
    gains = gains_of(b)
    point = ReferencePoint(position, velocity, acceleration)
    if ahead != 0.0:
        point = extrapolated(point, ahead)
    new = controller_step(gains, state_of(a), point, x1, dt, memory)
    store(new, a)
    return state_values(gains, new)


@compiled
def array_forecast(b: np.ndarray, a: np.ndarray, memory: np.ndarray, references: np.ndarray,
                   dt: float, out: np.ndarray) -> None:
    forecast_commands(gains_of(b), state_of(a), memory, references, dt, out)


@compiled
def array_state_values(b: np.ndarray, a: np.ndarray) -> tuple[float, ...]:
    return state_values(gains_of(b), state_of(a))


COMMAND = STATE_FIELDS.index("command")


class Controller:
    """The law of ``config.mode``, switched live without a bump, with validated atomic
    parameter changes, and the learning's memory of the reference it follows
    (:meth:`follow_reference`).

    ``step`` computes one command per displacement sample; the output is always finite and
    inside [voltage_min, voltage_max]. ``gains``, ``loop`` and ``memory`` are what
    :func:`controller_step` takes, for a caller that runs many steps at once
    (piezo_control.analysis.simulation).
    """

    def __init__(self, config: ControllerConfig | Mapping[str, Any] | None = None) -> None:
        """``config``, or a mapping of parameter values over the defaults (read-only ones
        allowed, as at launch); ValueError if any is bad."""
        self.config = (config if isinstance(config, ControllerConfig)
                       else ControllerConfig.of(config))
        self._reference = (0.0, 0.0)  # reference_key of the waveform followed
        self._gains = gains_array(self.config)  # array_step's form of the configuration
        self._state = np.zeros(STATE_SIZE)
        self.memory = np.zeros((MEMORY_ROWS, MEMORY_SAMPLES))
        self.reset()
        self._compile()

    @property
    def gains(self) -> ControlGains:
        return control_gains(self.config, *self._reference)

    @property
    def loop(self) -> ControllerState:
        return state_of(self._state)

    @loop.setter
    def loop(self, state: ControllerState) -> None:
        store(state, self._state)
        self._values = array_state_values(self._gains, self._state)

    def _compile(self) -> None:
        """Compile (or load from numba's cache) now whatever a sample, a parameter change, a
        mode switch or a resume will call, so that no first call stalls the loop. Nothing
        changes: a step with dt < 0 runs the whole step's code and holds."""
        s, config = self.loop, self.config
        law = config.adaptive.gains(config.voltage_min, config.voltage_max)
        array_step(self._gains, self._state.copy(), self.memory.copy(), 0.0, 0.0, 0.0, 1e-3,
                   0.0, -1.0)
        adaptive_align(s.estimates, s.command, s.reference, s.x1, s.velocity, law)
        integrator = pi_align(s.command, 0.0, config.pi.kp, config.pi.ki, config.period)
        finite_state(s._replace(estimates=project(s.estimates, law), integrator=integrator))
        feedforward_step(self.gains.feedforward, s.plays, s.bristle, s.reference, 0.0, 0.0)
        feedforward_at(self.gains.feedforward, s.plays, s.bristle, s.velocity)
        learning_offset(self.gains.learning, s.learning, self.memory)
        notch_steady(self.gains.notch, 0.0)
        self.forecast(np.zeros((1, 3)))

    def reset(self) -> None:
        """Integrator to zero, estimates to their initial values, learning's memory cleared,
        output to the safe 0 V."""
        self.memory[:] = 0.0
        self.loop = ControllerState(False, 0.0, 0.0, AdaptiveTerms(),
                                    self.config.adaptive.initial_estimates(),
                                    self.config.safe_output, ReferencePoint(0.0, 0.0, 0.0), 0.0,
                                    LearningState(), (0.0,) * 8, 0.0, 0.0, (0.0, 0.0))

    def configure(self, changes: Mapping[str, Any]) -> None:
        """Apply a set of changes atomically; ValueError, with nothing changed, if any is bad.
        Changed projection bounds clamp the estimates at once; a new law or feedforward is
        seeded so the output does not jump, a new notch starts at rest at the last command."""
        new = self.config.with_changes(changes)
        old, self.config, self._gains = self.config, new, gains_array(new, *self._reference)
        if new.adaptive is not old.adaptive:  # the projection's bounds may have moved
            law = new.adaptive.gains(new.voltage_min, new.voltage_max)
            self.loop = self.loop._replace(estimates=project(self.loop.estimates, law))
        if new.mode != old.mode or new.feedforward != old.feedforward:
            self._align()
        if new.notch != old.notch:
            self.loop = self.loop._replace(notch=notch_steady(self.gains.notch, self.loop.command))

    def follow_reference(self, waveform: Waveform | None) -> None:
        """The reference generator's waveform (None: unknown), for the learning's period when
        learning_period is 0; a change of it clears the memory at the next step."""
        self._reference = reference_key(waveform)
        self._gains = gains_array(self.config, *self._reference)

    def _align(self) -> None:
        """Seed the law of the configuration so its first output equals the last one (unless
        the seed would not be finite: then the law starts from its state as it is)."""
        s, config, gains = self.loop, self.config, self.gains
        feedforward = feedforward_at(gains.feedforward, s.plays, s.bristle, s.velocity)
        law_share = s.command - feedforward
        reference = s.reference._replace(position=s.reference.position + learning_offset(
            gains.learning, s.learning, self.memory))
        if config.mode is Mode.PI:
            seeded = s._replace(integrator=pi_align(
                law_share, reference.position - s.x1, config.pi.kp, config.pi.ki,
                config.period))
        else:
            terms, estimates = adaptive_align(s.estimates, law_share, reference, s.x1,
                                              s.velocity, gains.adaptive)
            seeded = s._replace(terms=terms, estimates=estimates)
        if finite_state(seeded):
            self.loop = seeded._replace(feedforward=feedforward)

    def resume_from(self, command: float, reference: tuple[float, float, float],
                    x1: float) -> None:
        """After an outage of the input (a watchdog hold at ``command``): restart the velocity
        estimate at x1, so no difference is taken across the gap, and seed the current law as
        in a mode switch, so its next output for (reference, x1) equals ``command``. Nothing
        was integrated while no samples came, so nothing is wound up."""
        point = ReferencePoint(*map(float, reference))
        # the feedforward's plays moved to the reference, as the next step moves them
        plays, _, _ = feedforward_step(self.gains.feedforward, self.loop.plays, self.loop.bristle,
                                       point, 0.0, 0.0)
        self.loop = self.loop._replace(started=True, velocity=0.0, command=float(command),
                                       reference=point, x1=float(x1), plays=plays)
        self._align()

    def skip(self, seconds: float) -> None:
        """Samples missed for ``seconds`` that no step's dt covered (an outage, a long gap): the
        learning's phase moves on with the reference, and its next update waits for a whole
        period of new errors."""
        g, s = self.gains.learning, self.loop.learning
        if g.samples and seconds > 0.0:
            self.loop = self.loop._replace(learning=s._replace(
                phase=(s.phase + seconds / g.period) % 1.0, collected=0.0))

    def step(self, reference: tuple[float, float, float], x1: float, dt: float,
             ahead: float = 0.0) -> float:
        """One command from one sample (see :func:`controller_step`), the reference advanced
        by ``ahead`` seconds first."""
        self._values = array_step(self._gains, self._state, self.memory, reference[0],
                                  reference[1], reference[2], ahead, x1, dt)
        return self._values[COMMAND]

    def forecast(self, references: np.ndarray) -> np.ndarray:
        """Eq. (P1): the commands of the next samples, ``references[j]`` (xm, xm', xm'') that of
        the j + 1-th after the last step's; nothing changes."""
        commands = np.empty(references.shape[0])
        array_forecast(self._gains, self._state, self.memory, references, self.config.period,
                       commands)
        return commands

    def state_values(self) -> tuple[float, ...]:
        """The fields of controller_state, in STATE_FIELDS order."""
        return self._values

    def state(self) -> dict[str, float]:
        """The named fields of controller_state, in STATE_FIELDS order."""
        return dict(zip(STATE_FIELDS, self._values))
