"""The controller's gains and state as the compiled step reads them, and their layouts as
float arrays.

numba unboxes an array in one step and a tuple element by element, so
:class:`~piezo_control.control.controller.Controller` keeps the gains and the state as float
arrays, and :func:`gains_of` and :func:`state_of` name their elements again inside
(test_core_control checks that each layout round-trips).
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np

from piezo_control.control.feedforward import FeedforwardGains, Plays
from piezo_control.control.laws.adaptive import AdaptiveGains, AdaptiveTerms, Estimates
from piezo_control.control.laws.pi import PIGains
from piezo_control.control.learning import Biquad, LearningGains, LearningState
from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms import ReferencePoint


class ControlGains(NamedTuple):
    """Everything a step reads of the configuration (``controller.control_gains`` makes it)."""

    mode: int  # Mode.index
    velocity_cutoff: float  # [Hz]
    voltage_min: float  # [V]
    voltage_max: float  # [V]
    pi: PIGains
    adaptive: AdaptiveGains
    learning: LearningGains
    feedforward: FeedforwardGains
    notch: Biquad  # eq. (N1)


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
    learning: LearningState
    plays: Plays  # eq. (H2) of the reference
    bristle: float  # z of eq. (H4) [m]
    feedforward: float  # u_ff of eq. (H1) or (H3) [V]
    notch: tuple[float, float]  # eq. (N1)'s state


@compiled
def gains_of(b: np.ndarray) -> ControlGains:
    return ControlGains(
        int(b[0]), b[1], b[2], b[3], PIGains(b[4], b[5]),
        AdaptiveGains(b[6], b[7], b[8], b[9] != 0.0, b[10], b[11], b[12], b[13], b[14], b[15],
                      (b[16], b[17], b[18], b[19]), b[20], (b[21], b[22], b[23], b[24]),
                      (b[25], b[26], b[27], b[28]), b[29] != 0.0),
        LearningGains(b[30] != 0.0, int(b[31]), b[32], b[33], b[34], int(b[35]), b[36], b[37],
                      (b[38], b[39], b[40], b[41], b[42]), (b[43], b[44], b[45])),
        FeedforwardGains(int(b[46]), b[47], b[48], b[49],
                         (b[50], b[51], b[52], b[53], b[54], b[55], b[56], b[57]),
                         (b[58], b[59], b[60], b[61], b[62])),
        (b[63], b[64], b[65], b[66], b[67]))


STATE_SIZE = 36  # the floats of a ControllerState


@compiled
def state_of(a: np.ndarray) -> ControllerState:
    return ControllerState(
        a[0] != 0.0, a[1], a[2], AdaptiveTerms(a[3], a[4], (a[5], a[6], a[7], a[8])),
        Estimates(a[9], a[10], a[11], a[12], a[13]), a[14], ReferencePoint(a[15], a[16], a[17]),
        a[18], LearningState(a[19], a[20], a[21], a[22], a[23]),
        (a[24], a[25], a[26], a[27], a[28], a[29], a[30], a[31]), a[32], a[33], (a[34], a[35]))


@compiled
def store(s: ControllerState, a: np.ndarray) -> None:
    """Write ``s`` into ``a`` in the layout :func:`state_of` reads."""
    t, e, r = s.terms, s.estimates, s.reference
    a[0], a[1], a[2] = 1.0 if s.started else 0.0, s.velocity, s.integrator
    a[3], a[4] = t.z1, t.z2
    a[5], a[6], a[7], a[8] = t.regressor
    a[9], a[10], a[11], a[12], a[13] = e.ke, e.theta0, e.theta1, e.theta2, e.theta3
    a[14], a[15], a[16], a[17], a[18] = s.command, r.position, r.velocity, r.acceleration, s.x1
    a[19], a[20], a[21], a[22], a[23] = s.learning
    a[24], a[25], a[26], a[27], a[28], a[29], a[30], a[31] = s.plays
    a[32], a[33], a[34], a[35] = s.bristle, s.feedforward, s.notch[0], s.notch[1]


@compiled
def finite_state(s: ControllerState) -> bool:
    """Every float of the state that a step integrates is finite."""
    est = s.estimates
    return (math.isfinite(s.velocity) and math.isfinite(s.integrator)
            and math.isfinite(s.terms.z1) and math.isfinite(s.terms.z2)
            and math.isfinite(est.ke) and math.isfinite(est.theta0)
            and math.isfinite(est.theta1) and math.isfinite(est.theta2)
            and math.isfinite(est.theta3) and math.isfinite(s.bristle))
