"""The controller's gains and state as the compiled step reads them (:class:`ControlGains`,
:class:`ControllerState`), the gains made from the configuration (:func:`control_gains`), and
their float-array layouts, written from these declarations (:mod:`.packing`).

numba unboxes an array in one step and a tuple element by element, so
:class:`~piezo_control.control.controller.Controller` keeps the gains and the state as float
arrays: :func:`pack_gains` and :func:`store_state` fill them, :func:`unpack_gains` and
:func:`unpack_state` name their elements again inside the compiled step (test_core_control
checks that each layout round-trips). A new field is one line in its NamedTuple here or in its
law's or layer's module, and its value where the configuration makes it.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from piezo_control.control.config import ControllerConfig
from piezo_control.control.feedforward import FeedforwardGains, Plays
from piezo_control.control.laws.law import LawSetting
from piezo_control.control.laws.registry import LawGains, LawStates
from piezo_control.control.learning import (
    Biquad,
    LearningGains,
    LearningState,
    adaptation_factor,
    learning_gains,
)
from piezo_control.numerics.jit import compiled
from piezo_control.numerics.packing import layout, replacing
from piezo_control.references.waveforms import ReferencePoint


class ControlGains(NamedTuple):
    """Everything a step reads of the configuration (:func:`control_gains` makes it)."""

    mode: int  # Mode.index: the law that runs
    velocity_cutoff: float  # [Hz]
    voltage_min: float  # [V]
    voltage_max: float  # [V]
    laws: LawGains  # each law's gains, under its name
    learning: LearningGains
    feedforward: FeedforwardGains
    notch: Biquad  # eq. (N1)


class ControllerState(NamedTuple):
    """What the controller carries from one sample to the next."""

    started: bool  # a sample came since the reset: the velocity filter has x1 to difference
    velocity: float  # x2, the filtered velocity estimate [m/s]
    laws: LawStates  # each law's state, under its name
    command: float  # the last command [V]
    reference: ReferencePoint  # of the last accepted sample
    x1: float  # the last accepted displacement sample [m]
    learning: LearningState
    plays: Plays  # eq. (H2) of the reference
    bristle: float  # z of eq. (H4) [m]
    feedforward: float  # u_ff of eq. (H1) or (H3) [V]
    notch: tuple[float, float]  # eq. (N1)'s state


def control_gains(config: ControllerConfig, reference_period: float = 0.0,
                  reference_key: float = 0.0) -> ControlGains:
    """The step's gains.

    Parameters
    ----------
    config : ControllerConfig
        The configuration.
    reference_period : float, optional
        The period of the reference followed [s]; 0: not periodic.
    reference_key : float, optional
        Its shape's key (:func:`~piezo_control.control.learning.reference_key`).

    Returns
    -------
    ControlGains
    """
    learning = learning_gains(config.learning, config.period, reference_period, reference_key)
    setting = LawSetting(config.voltage_min, config.voltage_max,
                         config.feedforward.carries_friction,
                         adaptation_factor(config.learning, learning))
    laws = LawGains(*(law.gains(setting) for law in config.law_sections))
    return ControlGains(config.mode.index, config.velocity_cutoff, config.voltage_min,
                        config.voltage_max, laws, learning,
                        config.feedforward.gains(config.law.feedforward_spring),
                        config.notch.coefficients(config.period))


GAINS_LAYOUT = layout(ControlGains)
STATE_LAYOUT = layout(ControllerState)
LAW_STATES_LAYOUT = layout(LawStates)
GAINS_SIZE, STATE_SIZE = GAINS_LAYOUT.size, STATE_LAYOUT.size  # floats of each array
# Module globals, as numba calls them.
pack_gains, unpack_gains = GAINS_LAYOUT.pack, GAINS_LAYOUT.unpack
unpack_state, store_state = STATE_LAYOUT.unpack, STATE_LAYOUT.store
finite_law_states = LAW_STATES_LAYOUT.finite
#: ``with_learning(state, learning)``: the state with its learning's replaced.
with_learning = replacing(ControllerState, "learning")


@compiled
def finite_state(s: ControllerState) -> bool:
    """Every float of the state that a step integrates is finite: the velocity estimate, the
    bristle deflection and every law's state."""
    return math.isfinite(s.velocity) and math.isfinite(s.bristle) and finite_law_states(s.laws)
