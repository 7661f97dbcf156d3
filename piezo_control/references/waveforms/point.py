"""The reference point xm, xm', xm'' the laws take, and the points made from others: advanced
in time (:func:`extrapolated`), between two (:func:`interpolated`), approached from rest
(:func:`approached`).
"""

from __future__ import annotations

from typing import NamedTuple

from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms.edges import smoothstep


class ReferencePoint(NamedTuple):
    """xm [m], xm' [m/s], xm'' [m/s^2] at one instant (a tuple: the compiled laws take it).

    Parameters
    ----------
    position : float
        xm [m].
    velocity : float
        xm' [m/s].
    acceleration : float
        xm'' [m/s^2].
    """

    position: float
    velocity: float
    acceleration: float

    def extrapolated(self, dt: float) -> ReferencePoint:
        """The point dt seconds later (:func:`extrapolated`).

        Parameters
        ----------
        dt : float
            How far ahead [s].

        Returns
        -------
        ReferencePoint
        """
        return extrapolated(self, dt)


@compiled
def extrapolated(point: ReferencePoint, dt: float) -> ReferencePoint:
    """The point dt seconds later by its second-order Taylor expansion (a reference that
    arrives at a lower rate than the samples, or between them, is advanced to the sample).

    Parameters
    ----------
    point : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2].
    dt : float
        How far ahead [s] (negative: back).

    Returns
    -------
    ReferencePoint
        The point at dt, its acceleration held.
    """
    return ReferencePoint(
        point.position + dt * (point.velocity + 0.5 * dt * point.acceleration),
        point.velocity + dt * point.acceleration,
        point.acceleration,
    )


def interpolated(a: ReferencePoint, b: ReferencePoint, h: float, t: float) -> ReferencePoint:
    """The point t seconds after ``a`` on the quintic that meets ``a`` and ``b`` (h seconds
    later) in position, velocity and acceleration: exact on a square edge's smoothstep. Not
    compiled: the controller calls it from Python once a sample, where a compiled call's
    dispatch costs more than the arithmetic.

    Parameters
    ----------
    a, b : ReferencePoint
        The points at both ends: xm [m], xm' [m/s], xm'' [m/s^2].
    h : float
        b's time after a's [s], > 0.
    t : float
        The time after a's [s].

    Returns
    -------
    ReferencePoint
        The quintic's point at t.
    """
    gap = b.position - (a.position + h * (a.velocity + 0.5 * h * a.acceleration))
    slope = h * (b.velocity - (a.velocity + h * a.acceleration))
    bend = h * h * (b.acceleration - a.acceleration)
    c3 = (20.0 * gap - 8.0 * slope + bend) / (2.0 * h**3)
    c4 = (-30.0 * gap + 14.0 * slope - 2.0 * bend) / (2.0 * h**4)
    c5 = (12.0 * gap - 6.0 * slope + bend) / (2.0 * h**5)
    return ReferencePoint(
        a.position + t * (a.velocity + t * (0.5 * a.acceleration + t * (c3 + t * (c4 + t * c5)))),
        a.velocity + t * (a.acceleration + t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5))),
        a.acceleration + t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5)),
    )


def approached(origin: float, target: ReferencePoint, t: float,
               duration: float) -> ReferencePoint:
    """``target`` reached from rest at ``origin`` [m] over ``duration`` [s], t seconds in:
    origin + E(t / duration) (target - origin), with its derivatives (E the quintic smoothstep,
    so position, velocity and acceleration join both ends without a step).

    Parameters
    ----------
    origin : float
        The position at rest at t = 0 [m].
    target : ReferencePoint
        The point reached: xm [m], xm' [m/s], xm'' [m/s^2].
    t : float
        The time since the start [s].
    duration : float
        Of the approach [s], > 0.

    Returns
    -------
    ReferencePoint
        The point at t.
    """
    e, de, dde = smoothstep(t / duration)
    gap = target.position - origin
    return ReferencePoint(
        origin + e * gap,
        e * target.velocity + de * gap / duration,
        e * target.acceleration + 2.0 * de * target.velocity / duration
        + dde * gap / duration**2,
    )
