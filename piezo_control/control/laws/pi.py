"""PI with conditional-integration anti-windup: u = kp e + ki integral(e), e = xm - x1."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from piezo_control.control.laws.law import Law, LawConfig, LawSetting
from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.params.config import parameter
from piezo_control.params.spec import BIG
from piezo_control.references.waveforms import ReferencePoint


@dataclass(frozen=True)
class PIConfig(LawConfig):
    """The PI law's parameters (``kp``, ``ki``)."""

    # By default the demo's gains for px300 (config/px300_demo.yaml says how they were chosen).
    kp: float = parameter(12501.0, "V/m", "PI proportional gain", 0.0, BIG)
    ki: float = parameter(4.167e6, "V/(m s)", "PI integral gain", 0.0, BIG)

    def gains(self, setting: LawSetting | None = None) -> PIGains:
        """The gains the compiled law reads; PI takes nothing of the ``setting``.

        Parameters
        ----------
        setting : LawSetting, optional
            Unread: the limits come with each step.

        Returns
        -------
        PIGains
        """
        return PIGains(self.kp, self.ki)

    def initial_state(self) -> PIState:
        """The integrator at 0 V."""
        return PIState()

    def cannot_act(self) -> str | None:
        """Why this PI outputs 0 V whatever the error, or None."""
        return "kp = ki = 0: the PI law outputs 0 V" if self.kp == 0.0 == self.ki else None


class PIGains(NamedTuple):
    """What the compiled step reads of :class:`PIConfig`."""

    kp: float  # [V/m]
    ki: float  # [V/(m s)]


class PIState(NamedTuple):
    """What the PI law carries from sample to sample."""

    integrator: float = 0.0  # the integral term's share of the output [V]


@compiled
def pi_command(
    integrator: float, error: float, kp: float, ki: float, dt: float, low: float, high: float
) -> tuple[float, float]:
    """(u, integrator): u = kp e + ki integral(e), e = xm - x1, with conditional-integration
    anti-windup.

    The integrator holds volts (ki is applied before integrating), so a changed ki acts from the
    next sample without a bump. While the output is saturated the integrator only moves in the
    direction that leaves saturation, so it never winds up.

    Parameters
    ----------
    integrator : float
        The integral term [V] before the sample.
    error : float
        e = xm - x1 [m].
    kp : float
        Proportional gain [V/m].
    ki : float
        Integral gain [V/(m s)].
    dt : float
        Sample period [s].
    low, high : float
        The output's limits [V].

    Returns
    -------
    u : float
        The command [V], in [low, high].
    integrator : float
        The integral term [V] after the sample.
    """
    proportional = kp * error
    step = ki * error * dt
    unsaturated = proportional + integrator + step
    deeper = (unsaturated > high and step > 0.0) or (unsaturated < low and step < 0.0)
    integrator = integrator + (0.0 if deeper else step)
    return clamp(proportional + integrator, low, high), integrator


@compiled
def pi_align(command: float, error: float, kp: float, ki: float, dt: float) -> float:
    """Bumpless transfer: the integrator [V] that makes the next output, one step of dt [s]
    later, equal ``command`` [V] for the same error [m] (that step integrates ki e dt before it
    outputs); kp [V/m], ki [V/(m s)]."""
    return command - kp * error - ki * error * dt


@compiled
def pi_law(g: PIGains, s: PIState, reference: ReferencePoint, x1: float, x2: float, low: float,
           high: float, dt: float) -> tuple[float, PIState]:
    """:func:`pi_command` in the form of :attr:`Law.command` (x2 unread)."""
    u, integrator = pi_command(s.integrator, reference.position - x1, g.kp, g.ki, dt, low, high)
    return u, PIState(integrator)


def pi_law_align(g: PIGains, s: PIState, command: float, reference: ReferencePoint, x1: float,
                 x2: float, dt: float) -> PIState:
    """:func:`pi_align` in the form of :attr:`Law.align`."""
    return PIState(pi_align(command, reference.position - x1, g.kp, g.ki, dt))


PI = Law("pi", "PI", PIConfig, PIGains, PIState, pi_law, pi_law_align)
