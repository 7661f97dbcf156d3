"""The controller's compiled step: one command from one sample (:func:`controller_step`), the
commands it predicts for the next samples (:func:`forecast_commands`, eq. (P1) of
:mod:`.forecast`), and the controller_state values of a state (:func:`state_values`).

A step is the velocity estimate, the learning's shaped reference (L1), the law of the gains'
``mode`` with the feedforward (H1)/(H3) in its clamp, the output path's notch (N1) and the clamp
into the limits (:func:`command_step`); then the sample's error goes into the learning's
memory (L2), which updates at a period's end (L3). A forecast runs the same command steps and
records nothing.
"""

from __future__ import annotations

import math

import numpy as np

from piezo_control.control.config import Mode
from piezo_control.control.feedforward import feedforward_step
from piezo_control.control.laws.registry import law_command
from piezo_control.control.layout import (
    ControlGains,
    ControllerState,
    finite_state,
    with_learning,
)
from piezo_control.control.learning import (
    learning_ahead,
    learning_offset,
    learning_pass,
    learning_record,
    learning_start,
)
from piezo_control.control.notch import notch_step
from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms import ReferencePoint

_ADAPTIVE = Mode.ADAPTIVE.index  # a global: numba compiles it in as a constant


@compiled
def filtered_velocity(velocity: float, previous: float, x1: float, dt: float,
                      cutoff: float) -> float:
    """x2 from displacement samples: the backward difference through a first-order low-pass.

    Parameters
    ----------
    velocity : float
        The estimate before the sample [m/s].
    previous, x1 : float
        The last displacement sample and this one [m].
    dt : float
        The time between them [s], above 0.
    cutoff : float
        The low-pass corner [Hz].

    Returns
    -------
    float
        The estimate after the sample [m/s].
    """
    raw = (x1 - previous) / dt
    gain = 1.0 - math.exp(-2.0 * math.pi * cutoff * dt)
    return velocity + gain * (raw - velocity)


@compiled
def controller_step(
    g: ControlGains, s: ControllerState, reference: ReferencePoint, x1: float, dt: float,
    memory: np.ndarray,
) -> ControllerState:
    """:func:`sample_step` of a closed loop: the offline loop's step."""
    return sample_step(g, s, reference, x1, dt, memory, True)


@compiled
def sample_step(
    g: ControlGains, s: ControllerState, reference: ReferencePoint, x1: float, dt: float,
    memory: np.ndarray, closed: bool,
) -> ControllerState:
    """One command (the new state's ``command``) from one sample: :func:`command_step` on the
    learning state of this sample's gains, then the sample's error into the learning's
    ``memory`` (L2), which updates at a period's end (L3).

    An open loop (``closed`` False: the plant is not applying the commands) neither integrates
    nor adapts (the law's step integrates over no time) nor learns (:func:`learning_pass`):
    its error says nothing of what the commands do.

    An unusable sample (a non-finite value, dt < 0), or one whose step would leave a non-finite
    state (an overflow, 0 * inf), holds the last command and changes nothing: one bad value must
    not poison the filter or the estimates, and a degenerate step must never reach the amplifier.

    Parameters
    ----------
    g : ControlGains
        The gains.
    s : ControllerState
        The state after the last sample.
    reference : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2] at the sample.
    x1 : float
        The displacement sample [m].
    dt : float
        The time since the last sample [s].
    memory : np.ndarray
        The learning's memory, MEMORY_ROWS x MEMORY_SAMPLES; updated.
    closed : bool
        The plant applies the commands.

    Returns
    -------
    ControllerState
        The state after the sample; its ``command`` [V] is the output.
    """
    if not (dt >= 0.0 and math.isfinite(x1) and math.isfinite(dt)
            and math.isfinite(reference.position) and math.isfinite(reference.velocity)
            and math.isfinite(reference.acceleration)):
        return s
    learning = learning_start(g.learning, s.learning, memory)
    ok, new = command_step(g, with_learning(s, learning), reference, x1, dt, memory,
                           dt if closed else 0.0)
    if not ok:
        return s
    if not closed:
        return with_learning(new, learning_pass(g.learning, learning, memory, dt))
    return with_learning(new, learning_record(g.learning, learning, memory,
                                              reference.position - x1, dt,
                                              not g.voltage_min < new.command < g.voltage_max))


@compiled
def command_step(
    g: ControlGains, s: ControllerState, reference: ReferencePoint, x1: float, dt: float,
    memory: np.ndarray, law_dt: float,
) -> tuple[bool, ControllerState]:
    """One sample's command: the velocity estimate, the learning's offset (L1), the feedforward
    (H1)/(H3), the law of ``g.mode`` inside the limits less u_ff, the notch (N1), the clamp.

    Parameters are those of :func:`controller_step`, and ``law_dt`` [s], the time the law
    integrates over (its integrator, its estimates): dt, or 0 on an open loop. The memory is
    only read.

    Returns
    -------
    ok : bool
        False if a value of the new state would not be finite.
    state : ControllerState
        The state after the sample, or ``s`` when not ok.
    """
    velocity = s.velocity
    if s.started and dt > 0.0:
        velocity = filtered_velocity(velocity, s.x1, x1, dt, g.velocity_cutoff)
    law_reference = ReferencePoint(
        reference.position + learning_offset(g.learning, s.learning, memory), reference.velocity,
        reference.acceleration)
    plays, bristle, feedforward = feedforward_step(g.feedforward, s.plays, s.bristle, reference,
                                                   velocity * dt if s.started else 0.0, dt)
    # the law saturates (and stops integrating) where the law's share plus u_ff reach a limit
    low, high = g.voltage_min - feedforward, g.voltage_max - feedforward
    u, laws = law_command(g.mode, g.laws, s.laws, law_reference, x1, velocity, low, high,
                          law_dt)
    # the output path: what acts on the law's command before the limits goes here
    u, notch = notch_step(g.notch, s.notch, u + feedforward)
    new = ControllerState(True, velocity, laws, clamp(u, g.voltage_min, g.voltage_max),
                          reference, x1, s.learning, plays, bristle, feedforward, notch)
    if not (math.isfinite(u) and finite_state(new)):
        return False, s
    return True, new


@compiled
def forecast_commands(g: ControlGains, s: ControllerState, memory: np.ndarray,
                      references: np.ndarray, dt: float, out: np.ndarray) -> None:
    """Eq. (P1): into ``out[j]`` the command of the sample j + 1 after the one that left ``s``,
    on ``references[j]`` and a displacement on that reference. A step that would not be finite
    holds the command before it.

    Parameters
    ----------
    g : ControlGains
        The gains.
    s : ControllerState
        The state after the last sample.
    memory : np.ndarray
        The learning's memory; only read.
    references : np.ndarray
        N x 3: xm [m], xm' [m/s], xm'' [m/s^2] of each sample ahead.
    dt : float
        The sample period [s].
    out : np.ndarray
        N: the commands [V].
    """
    for j in range(references.shape[0]):
        point = ReferencePoint(references[j, 0], references[j, 1], references[j, 2])
        ok, new = command_step(g, s, point, point.position, dt, memory, dt)
        if ok:
            s = with_learning(new, learning_ahead(g.learning, new.learning, dt))
        out[j] = s.command


@compiled
def state_values(g: ControlGains, s: ControllerState) -> tuple[float, ...]:
    """The fields of controller_state, in STATE_FIELDS order: the PI law's integrator and the
    adaptive law's terms and estimates among them (the message's layout names those laws).

    Parameters
    ----------
    g : ControlGains
        The gains (for the ``adaptive`` flag).
    s : ControllerState
        The state.

    Returns
    -------
    tuple of float
        xm [m], xm' [m/s], xm'' [m/s^2], x1 [m], x2 [m/s], e [m], u [V], integrator [V],
        z1 [m], z2 [m/s], KE_hat [m/(s^2 V)], theta0_hat [m/s^2], theta1_hat [1/s^2],
        theta2_hat [1/s], theta3_hat [m/s^2], adaptive (1.0 or 0.0).
    """
    adaptive, reference = s.laws.adaptive, s.reference
    est, terms = adaptive.estimates, adaptive.terms
    return (reference.position, reference.velocity, reference.acceleration, s.x1, s.velocity,
            reference.position - s.x1, s.command, s.laws.pi.integrator, terms.z1, terms.z2,
            est.ke, est.theta0, est.theta1, est.theta2, est.theta3,
            1.0 if g.mode == _ADAPTIVE else 0.0)


