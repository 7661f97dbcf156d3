"""PI with conditional-integration anti-windup: u = kp e + ki integral(e), e = xm - x1."""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled
from piezo_control.params.spec import BIG, Config, parameter


@dataclass(frozen=True)
class PIConfig(Config):
    # By default the demo's gains for px300 (config/px300_demo.yaml says how they were chosen).
    kp: float = parameter(12501.0, "V/m", "PI proportional gain", 0.0, BIG)
    ki: float = parameter(4.167e6, "V/(m s)", "PI integral gain", 0.0, BIG)

    def gains(self) -> PIGains:
        return PIGains(self.kp, self.ki)

    def cannot_act(self) -> str | None:
        """Why this PI outputs 0 V whatever the error, or None."""
        return "kp = ki = 0: the PI law outputs 0 V" if self.kp == 0.0 == self.ki else None


class PIGains(NamedTuple):
    """What the compiled step reads of :class:`PIConfig`."""

    kp: float  # [V/m]
    ki: float  # [V/(m s)]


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
