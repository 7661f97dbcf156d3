"""The controller: one command per displacement sample from the law ``mode`` names, its state
carried from sample to sample (:class:`Controller`).

The step is compiled (:mod:`piezo_control.numerics.jit`) on floats and named tuples: the
configuration (:mod:`.config`) as :class:`~.layout.ControlGains`, the state as
:class:`~.layout.ControllerState` (both in :mod:`.layout`), one step as
:func:`~.step.controller_step`. :class:`Controller` holds both as float arrays in their
layouts, for the controller runtime (:mod:`.runtime`); the offline loop
(:mod:`piezo_control.analysis.simulation`) runs the same step on the same values.

To add a law, two edits:

1. ``control/laws/<name>.py``: its parameters, a frozen dataclass of :class:`~.laws.law.LawConfig`
   (``parameter(default, unit, description, low, high)`` fields, names no other section uses)
   with ``gains(setting)`` and ``initial_state()``, and ``feedforward_spring`` or
   ``cannot_act()`` if they apply; the NamedTuples of its gains and of its state (fields float,
   int, bool, fixed-length tuples, NamedTuples); its compiled ``command(gains, state,
   reference, x1, x2, low, high, dt) -> (u, state)``; its bumpless ``align(gains, state,
   command, reference, x1, x2, dt) -> state``, and ``conform(gains, state) -> state`` if its
   parameters bound its state; all gathered in ``Law(name, summary, Config, Gains, State,
   command, align[, conform])`` (:class:`~.laws.law.Law`; ``laws/pi.py`` is the smallest).
2. That Law at the end of :data:`~.laws.registry.LAWS` (``control/laws/registry.py``).

From the registry follow its choice of ``mode`` (``Mode.<NAME>``, its summary in the
description), its section ``config.laws.<name>`` (its parameters join the table; then
``tools/param_tables.py --write``), its gains in ``ControlGains.laws`` and its state in
``ControllerState.laws`` with their array layouts, its branch in the step's dispatch, and its
reset, mode switch, resume and parameter changes here. Only controller_state, a message of
fixed fields, names laws (the PI integrator, the adaptive terms and estimates:
:func:`~.step.state_values`); a check across sections goes in ``ControllerConfig``.

To add a gain: one field in its NamedTuple (its law's or layer's gains, or
:class:`~.layout.ControlGains`) and its value where the configuration makes it (that section's
``gains``, or :func:`~.layout.control_gains`); the array layouts and their sizes follow from
the fields (:mod:`.packing`). A field of the state likewise, plus its value where the step
makes it and its start in :meth:`Controller.reset`.

Around the law, each a section of the configuration and a module of its equations: learning of
a periodic reference's error (:mod:`.learning`, eq. (L1)-(L5): it shapes the law's reference
and keeps one period in the :class:`Controller`'s fixed-size memory), the hysteresis
feedforward inside the law's clamp (:mod:`.feedforward`, eq. (H1)-(H4)) and the output
path's notch (:mod:`.notch`, eq. (N1)); after it, the forecast of the next commands
(:mod:`.forecast`, eq. (P1))."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from piezo_control.control.config import ControllerConfig
from piezo_control.control.feedforward import feedforward_at, feedforward_step
from piezo_control.control.laws.registry import LAWS, LawStates
from piezo_control.control.layout import (
    STATE_SIZE,
    ControlGains,
    ControllerState,
    control_gains,
    finite_state,
    pack_gains,
    store_state,
    unpack_gains,
    unpack_state,
)
from piezo_control.control.learning import (
    MEMORY_ROWS,
    MEMORY_SAMPLES,
    LearningState,
    learning_offset,
    reference_key,
)
from piezo_control.control.notch import notch_steady
from piezo_control.control.step import forecast_commands, sample_step, state_values
from piezo_control.numerics.jit import compiled
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.references.scan import ScanPattern
from piezo_control.references.waveforms import ReferencePoint, Waveform, extrapolated

# The Controller's entry points into the compiled step, on the arrays of :mod:`.layout`.


@compiled
def packed_step(packed_gains: np.ndarray, packed_state: np.ndarray, memory: np.ndarray,
                position: float, velocity: float, acceleration: float, ahead: float, x1: float,
                dt: float, closed: bool) -> tuple[float, ...]:
    """:func:`~.step.sample_step` on the packed gains and state.

    Parameters
    ----------
    packed_gains : np.ndarray
        The gains in their layout (:func:`~.layout.pack_gains`).
    packed_state : np.ndarray
        The state in its layout; overwritten with the state after the step.
    memory : np.ndarray
        The learning's memory, MEMORY_ROWS x MEMORY_SAMPLES; updated.
    position, velocity, acceleration : float
        The reference xm [m], xm' [m/s], xm'' [m/s^2].
    ahead : float
        How far [s] the reference is advanced first (0: as it is).
    x1 : float
        The displacement sample [m].
    dt : float
        The time since the last sample [s].
    closed : bool
        The plant applies the commands (False: no integrating, adapting or learning).

    Returns
    -------
    tuple of float
        The new state's controller_state values, in STATE_FIELDS order.
    """
    gains = unpack_gains(packed_gains)
    point = ReferencePoint(position, velocity, acceleration)
    if ahead != 0.0:
        point = extrapolated(point, ahead)
    new = sample_step(gains, unpack_state(packed_state), point, x1, dt, memory, closed)
    store_state(new, packed_state)
    return state_values(gains, new)


@compiled
def packed_forecast(packed_gains: np.ndarray, packed_state: np.ndarray, memory: np.ndarray,
                    references: np.ndarray, dt: float, out: np.ndarray) -> None:
    """:func:`~.step.forecast_commands` (eq. (P1)) on the packed gains and state: into
    ``out[j]`` [V] the command on ``references[j]`` (xm [m], xm' [m/s], xm'' [m/s^2]), dt [s]
    apart; nothing changes."""
    forecast_commands(unpack_gains(packed_gains), unpack_state(packed_state), memory, references,
                      dt, out)


@compiled
def packed_state_values(packed_gains: np.ndarray, packed_state: np.ndarray) -> tuple[float, ...]:
    """The controller_state values of the packed state, in STATE_FIELDS order."""
    return state_values(unpack_gains(packed_gains), unpack_state(packed_state))


COMMAND = STATE_FIELDS.index("command")


class Controller:
    """The law of ``config.mode``, switched live without a bump, with validated atomic
    parameter changes, and the learning's memory of the reference it follows
    (:meth:`follow_reference`).

    ``step`` computes one command per displacement sample; the output is always finite and
    inside [voltage_min, voltage_max]. ``gains``, ``carried_state`` and ``memory`` are what
    :func:`~.step.controller_step` takes, for a caller that runs many steps at once
    (piezo_control.analysis.simulation).

    Parameters
    ----------
    config : ControllerConfig or Mapping[str, Any], optional
        The configuration, or parameter values over the defaults (read-only ones allowed, as at
        launch); ValueError if any is bad.

    Attributes
    ----------
    config : ControllerConfig
        The configuration in force.
    memory : np.ndarray
        The learning's memory, MEMORY_ROWS x MEMORY_SAMPLES.
    """

    def __init__(self, config: ControllerConfig | Mapping[str, Any] | None = None) -> None:
        self.config = (config if isinstance(config, ControllerConfig)
                       else ControllerConfig.of(config))
        self._reference = (0.0, 0.0)  # reference_key of the waveform followed
        self._make_gains()
        self._packed_state = np.zeros(STATE_SIZE)
        self.memory = np.zeros((MEMORY_ROWS, MEMORY_SAMPLES))
        self.reset()
        self._compile()

    @property
    def gains(self) -> ControlGains:
        """The step's gains of the configuration and the reference followed."""
        return self._gains

    def _make_gains(self) -> None:
        """The gains (made once a change: a parameter set reads them several times) and their
        array, after a change of the configuration or of the reference followed."""
        self._gains = control_gains(self.config, *self._reference)
        self._packed_gains = pack_gains(self._gains)

    @property
    def carried_state(self) -> ControllerState:
        """What the controller carries from one sample to the next."""
        return unpack_state(self._packed_state)

    @carried_state.setter
    def carried_state(self, state: ControllerState) -> None:
        store_state(state, self._packed_state)
        self._values = packed_state_values(self._packed_gains, self._packed_state)

    def _compile(self) -> None:
        """Compile (or load from numba's cache) now whatever a sample, a parameter change, a
        mode switch or a resume will call, so that no first call stalls the loop. Nothing
        changes: a step with dt < 0 runs the whole step's code and holds."""
        s, gains = self.carried_state, self.gains
        packed_step(self._packed_gains, self._packed_state.copy(), self.memory.copy(), 0.0, 0.0,
                    0.0, 1e-3, 0.0, -1.0, True)
        for law in LAWS:
            law_gains, law_state = getattr(gains.laws, law.name), getattr(s.laws, law.name)
            law.align(law_gains, law_state, s.command, s.reference, s.x1, s.velocity,
                      self.config.period)
            law.conform(law_gains, law_state)
        finite_state(s)
        feedforward_step(gains.feedforward, s.plays, s.bristle, s.reference, 0.0, 0.0)
        feedforward_at(gains.feedforward, s.plays, s.bristle, s.velocity)
        learning_offset(gains.learning, s.learning, self.memory)
        notch_steady(gains.notch, 0.0)
        self.forecast(np.zeros((1, 3)))

    def reset(self) -> None:
        """Every law's state to its initial one (integrator 0, estimates as configured),
        learning's memory cleared, output to the safe 0 V."""
        self.memory[:] = 0.0
        laws = LawStates(*(section.initial_state() for section in self.config.law_sections))
        self.carried_state = ControllerState(
            False, 0.0, laws, self.config.safe_output, ReferencePoint(0.0, 0.0, 0.0), 0.0,
            LearningState(), (0.0,) * 8, 0.0, 0.0, (0.0, 0.0))

    def configure(self, changes: Mapping[str, Any]) -> None:
        """Apply a set of changes atomically.

        A law whose parameters changed conforms its state at once (changed projection bounds
        clamp the estimates); a new law or feedforward is seeded so the output does not jump, a
        new notch starts at rest at the last command.

        Parameters
        ----------
        changes : Mapping[str, Any]
            Parameter values by name; ValueError, with nothing changed, if any is bad.
        """
        new = self.config.with_changes(changes)
        old, self.config = self.config, new
        self._make_gains()
        changed = [law for law, before, after in zip(LAWS, old.law_sections, new.law_sections)
                   if after is not before]
        if changed:
            gains, s = self.gains.laws, self.carried_state
            self.carried_state = s._replace(laws=s.laws._replace(**{
                law.name: law.conform(getattr(gains, law.name), getattr(s.laws, law.name))
                for law in changed}))
        if new.mode != old.mode or new.feedforward != old.feedforward:
            self._align()
        if new.notch != old.notch:
            s = self.carried_state
            self.carried_state = s._replace(notch=notch_steady(self.gains.notch, s.command))

    def follow_reference(self, waveform: Waveform | ScanPattern | None) -> None:
        """The reference generator's waveform, for the learning's period when learning_period
        is 0; a change of it clears the memory at the next step.

        Parameters
        ----------
        waveform : Waveform, ScanPattern or None
            The generator's waveform, or its scan (the period its frame); None: unknown.
        """
        self._reference = reference_key(waveform)
        self._make_gains()

    def _align(self) -> None:
        """Seed the law of the configuration so its first output equals the last one (unless
        the seed would not be finite: then the law starts from its state as it is)."""
        s, config, gains = self.carried_state, self.config, self.gains
        feedforward = feedforward_at(gains.feedforward, s.plays, s.bristle, s.velocity)
        law_share = s.command - feedforward
        reference = s.reference._replace(position=s.reference.position + learning_offset(
            gains.learning, s.learning, self.memory))
        law = LAWS[config.mode.index]
        aligned = law.align(getattr(gains.laws, law.name), getattr(s.laws, law.name), law_share,
                            reference, s.x1, s.velocity, config.period)
        seeded = s._replace(laws=s.laws._replace(**{law.name: aligned}))
        if finite_state(seeded):
            self.carried_state = seeded._replace(feedforward=feedforward)

    def resume_from(self, command: float, reference: tuple[float, float, float],
                    x1: float) -> None:
        """After an outage of the input (a watchdog hold at ``command``): restart the velocity
        estimate at x1, so no difference is taken across the gap, and seed the current law as
        in a mode switch, so its next output for (reference, x1) equals ``command``. Nothing
        was integrated while no samples came, so nothing is wound up. The learning keeps its
        memory, and learns none of the resume's transient: its next update takes a whole period
        of errors from one period after the start ramp on (:meth:`hold_learning`).

        Parameters
        ----------
        command : float
            The command held [V].
        reference : tuple of float
            xm [m], xm' [m/s], xm'' [m/s^2] of the sample the law resumes at.
        x1 : float
            Its displacement [m].
        """
        point = ReferencePoint(*map(float, reference))
        s = self.carried_state
        # the feedforward's plays moved to the reference, as the next step moves them
        plays, _, _ = feedforward_step(self.gains.feedforward, s.plays, s.bristle, point, 0.0,
                                       0.0)
        self.carried_state = s._replace(started=True, velocity=0.0, command=float(command),
                                        reference=point, x1=float(x1), plays=plays)
        self._align()
        self.hold_learning(self.config.start_ramp + self.gains.learning.period)

    def hold_learning(self, seconds: float) -> None:
        """The errors of the next ``seconds`` [s] of samples are never learned: the learning's
        next update waits for a whole period of errors after them (the memory's correction
        still shapes the reference meanwhile)."""
        g, s = self.gains.learning, self.carried_state
        if g.samples:
            self.carried_state = s._replace(learning=s.learning._replace(
                collected=-seconds / self.config.period))

    def skip(self, seconds: float) -> None:
        """Samples missed for ``seconds`` [s] that no step's dt covered (an outage, a long gap):
        the learning's phase moves on with the reference, and its next update waits for a whole
        period of new errors."""
        g, s = self.gains.learning, self.carried_state
        if g.samples and seconds > 0.0:
            self.carried_state = s._replace(learning=s.learning._replace(
                phase=(s.learning.phase + seconds / g.period) % 1.0, collected=0.0))

    def step(self, reference: tuple[float, float, float], x1: float, dt: float,
             ahead: float = 0.0, closed: bool = True) -> float:
        """One command from one sample (see :func:`~.step.sample_step`).

        Parameters
        ----------
        reference : tuple of float
            xm [m], xm' [m/s], xm'' [m/s^2].
        x1 : float
            The displacement sample [m].
        dt : float
            The time since the last sample [s].
        ahead : float, optional
            How far [s] the reference is advanced first.
        closed : bool, optional
            The plant applies the commands; False (an open loop): the law neither integrates
            nor adapts, the learning learns nothing.

        Returns
        -------
        float
            The command [V], finite and within [voltage_min, voltage_max].
        """
        self._values = packed_step(self._packed_gains, self._packed_state, self.memory,
                                   reference[0], reference[1], reference[2], ahead, x1, dt,
                                   closed)
        return self._values[COMMAND]

    def forecast(self, references: np.ndarray) -> np.ndarray:
        """Eq. (P1): the commands of the next samples; nothing changes.

        Parameters
        ----------
        references : np.ndarray
            N x 3: row j the reference (xm [m], xm' [m/s], xm'' [m/s^2]) of the j + 1-th
            sample after the last step's.

        Returns
        -------
        np.ndarray
            The N commands [V].
        """
        commands = np.empty(references.shape[0])
        packed_forecast(self._packed_gains, self._packed_state, self.memory, references,
                        self.config.period, commands)
        return commands

    def state_values(self) -> tuple[float, ...]:
        """The fields of controller_state, in STATE_FIELDS order (SI units)."""
        return self._values

    def state(self) -> dict[str, float]:
        """The named fields of controller_state, in STATE_FIELDS order (SI units)."""
        return dict(zip(STATE_FIELDS, self._values))
