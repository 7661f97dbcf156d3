"""Hysteresis feedforward: an inverse Prandtl-Ishlinskii model of the stage, eq. (H1)-(H2), or
the LuGre friction of the stage's measured motion, eq. (H3)-(H4).

``hysteresis``: the command the stage needs to follow xm is modelled directly (the inverse
fitted, not the forward model inverted) as a weighted sum of play operators of the reference
taken ``lead`` ahead for the stage's lag:

    u_ff = b + sum_i w_i P_{r_i}[xm](t + lead),   r_i = i r,  i = 0..PLAYS-1        (H1)
    P_r[x]_k = min(max(P_r[x]_{k-1}, x_k - r), x_k + r)                            (H2)

(P_0 is the identity). The weights' cumulative sums stay positive for a monotone inverse.

``lugre``: the friction force of eq. (2)-(3) in volts of command, its bristle deflection z
driven by the stage's measured motion, the velocity estimate x2 (observer-based friction
compensation, Canudas de Wit et al. 1995, Section V):

    u_ff = s0 z + s1 z'                                                            (H3)
    z_k = z_ss + (z_k-1 - z_ss) exp(-s0 |dx| / g),   z_ss = sgn(dx) g / s0,
    g = fc + (fs - fc) exp(-(v / vs)^2),   v = x2,  dx = v dt                      (H4)

(H4) is eq. (3) solved exactly for a constant velocity over the sample. A rate-independent
inverse cannot know what the stage's own motion did to its friction: after a 10 ms step the
stage rings and settles near the loop's centre line, where (H1) assumes a branch; (H4) sees it.
The loop that (H4) closes through x2 needs the adaptive law's damping: PI refuses it.

:mod:`piezo_control.analysis.identify` fits either from an open-loop record. Under the adaptive
law, whose eq. (15) already feeds forward its spring term theta1_initial/ke_initial xm, that
much is taken off w_0; with ``lugre`` the law keeps its spring and leaves its own sgn friction
term out (:mod:`.laws.adaptive`). The feedforward is added inside the law's clamp and anti-windup
(:mod:`piezo_control.control.controller`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.params.config import Config, parameter
from piezo_control.params.spec import BIG
from piezo_control.references.waveforms import ReferencePoint, extrapolated

PLAYS = 8
Plays = tuple[float, float, float, float, float, float, float, float]


class Feedforward(StrEnum):
    """What is added to the law's command (parameter ``feedforward``)."""

    NONE = "none"
    HYSTERESIS = "hysteresis"  # eq. (H1)-(H2)
    LUGRE = "lugre"  # eq. (H3)-(H4)

    @property
    def index(self) -> int:
        """Its number in the compiled step (FeedforwardGains.kind)."""
        return list(Feedforward).index(self)


_HYSTERESIS, _LUGRE = Feedforward.HYSTERESIS.index, Feedforward.LUGRE.index


def _weight(i: int) -> float:
    return parameter(0.0, "V/m", f"w_{i} of eq. (H1): weight of the play operator of radius"
                     f" {i} r", -BIG, BIG)


@dataclass(frozen=True)
class FeedforwardConfig(Config):
    """The feedforward's parameters: its kind, eq. (H1)-(H2)'s and (H3)-(H4)'s."""

    feedforward: Feedforward = parameter(
        Feedforward.NONE, "", "feedforward added to the law's command: none, hysteresis (an"
        " inverse Prandtl-Ishlinskii model, eq. (H1)-(H2)) or lugre (the LuGre friction of the"
        " measured motion, eq. (H3)-(H4)), each fitted by piezo identify")
    feedforward_radius: float = parameter(4.3e-6, "m", "r of eq. (H1): play operator i has"
                                          " radius i r", 0.0, 1e-2)
    feedforward_lead: float = parameter(0.001, "s", "eq. (H1) takes the reference this far"
                                        " ahead", 0.0, 0.1)
    feedforward_bias: float = parameter(0.0, "V", "b of eq. (H1)", -BIG, BIG)
    feedforward_weight_0: float = _weight(0)
    feedforward_weight_1: float = _weight(1)
    feedforward_weight_2: float = _weight(2)
    feedforward_weight_3: float = _weight(3)
    feedforward_weight_4: float = _weight(4)
    feedforward_weight_5: float = _weight(5)
    feedforward_weight_6: float = _weight(6)
    feedforward_weight_7: float = _weight(7)
    feedforward_bristle_stiffness: float = parameter(
        0.0, "V/m", "s0 of eq. (H3)-(H4): the bristles' stiffness sigma0 over the force per volt",
        0.0, BIG)
    feedforward_bristle_damping: float = parameter(
        0.0, "V s/m", "s1 of eq. (H3): the bristles' damping sigma1 over the force per volt", 0.0,
        BIG)
    feedforward_coulomb: float = parameter(
        0.0, "V", "fc of eq. (H4): the Coulomb friction over the force per volt", 0.0, BIG)
    feedforward_stiction: float = parameter(
        0.0, "V", "fs of eq. (H4): the static friction over the force per volt", 0.0, BIG)
    feedforward_stribeck_velocity: float = parameter(
        1e-3, "m/s", "vs of eq. (H4): the Stribeck velocity", 1e-9, 10.0)

    def __post_init__(self) -> None:
        if self.feedforward is Feedforward.LUGRE and not (
                self.feedforward_bristle_stiffness > 0.0 and self.feedforward_coulomb > 0.0
                and self.feedforward_stiction > 0.0):
            raise ValueError("feedforward lugre needs feedforward_bristle_stiffness,"
                             " feedforward_coulomb and feedforward_stiction above 0 (piezo"
                             " identify fits them)")

    @property
    def carries_friction(self) -> bool:
        """The feedforward is the friction's: the adaptive law leaves its own sgn term out."""
        return self.feedforward is Feedforward.LUGRE

    @property
    def weights(self) -> Plays:
        return tuple(getattr(self, f"feedforward_weight_{i}") for i in range(PLAYS))  # type: ignore[return-value]

    def gains(self, spring: float) -> FeedforwardGains:
        """The gains the compiled feedforward reads.

        Parameters
        ----------
        spring : float
            What the law feeds forward of xm itself [V/m], taken off w_0 of eq. (H1).

        Returns
        -------
        FeedforwardGains
        """
        weights = self.weights
        friction = (self.feedforward_bristle_stiffness, self.feedforward_bristle_damping,
                    self.feedforward_coulomb, self.feedforward_stiction,
                    self.feedforward_stribeck_velocity)
        return FeedforwardGains(self.feedforward.index, self.feedforward_radius,
                                self.feedforward_lead, self.feedforward_bias,
                                (weights[0] - spring, *weights[1:]), friction)


class FeedforwardGains(NamedTuple):
    """What the compiled feedforward reads of :class:`FeedforwardConfig`."""

    kind: int  # Feedforward.index
    radius: float  # [m]
    lead: float  # [s]
    bias: float  # [V]
    weights: Plays  # [V/m]
    friction: tuple[float, float, float, float, float]  # s0, s1, fc, fs, vs of eq. (H3)-(H4)


@compiled
def play(previous: float, x: float, radius: float) -> float:
    """The play operator of eq. (H2): its output [m] at x [m] after ``previous`` [m], of
    ``radius`` [m]."""
    return min(max(previous, x - radius), x + radius)


@compiled
def plays_of(p: Plays, x: float, r: float) -> Plays:
    """Every play operator of eq. (H1) one sample on, at x [m], radius i r [m]."""
    return (x, play(p[1], x, r), play(p[2], x, 2.0 * r), play(p[3], x, 3.0 * r),
            play(p[4], x, 4.0 * r), play(p[5], x, 5.0 * r), play(p[6], x, 6.0 * r),
            play(p[7], x, 7.0 * r))


@compiled
def sliding_friction(g: FeedforwardGains, v: float) -> float:
    """g(v) of eq. (H4) [V] at velocity v [m/s]."""
    fc, fs, vs = g.friction[2], g.friction[3], g.friction[4]
    return fc + (fs - fc) * math.exp(-(v / vs) ** 2)


@compiled
def bristle_step(g: FeedforwardGains, z: float, dx: float, dt: float) -> tuple[float, float]:
    """One sample of eq. (H4); z stays as it is without the parameters.

    Parameters
    ----------
    g : FeedforwardGains
        The gains.
    z : float
        The bristle deflection before [m].
    dx : float
        The move over the sample [m].
    dt : float
        The sample's duration [s].

    Returns
    -------
    z : float
        The deflection after [m].
    rate : float
        Its mean rate over the sample [m/s].
    """
    s0 = g.friction[0]
    if not (s0 > 0.0 and dt > 0.0) or dx == 0.0:
        return z, 0.0
    friction = sliding_friction(g, dx / dt)
    if not friction > 0.0:
        return z, 0.0
    steady = math.copysign(friction / s0, dx)
    new = steady + (z - steady) * math.exp(-s0 * abs(dx) / friction)
    return new, (new - z) / dt


@compiled
def bristle_rate(g: FeedforwardGains, z: float, v: float) -> float:
    """z' of eq. (3) at velocity v [m/s]."""
    friction = sliding_friction(g, v)
    return v - g.friction[0] * abs(v) * z / friction if friction > 0.0 else 0.0


@compiled
def feedforward_command(g: FeedforwardGains, p: Plays, z: float, z_rate: float) -> float:
    """u_ff [V] of eq. (H1) from the play operators' outputs ``p`` [m], or of eq. (H3) from
    the bristle deflection z [m] and its rate [m/s]; 0 when off."""
    w = g.weights
    if g.kind == _LUGRE:
        return g.friction[0] * z + g.friction[1] * z_rate
    if g.kind != _HYSTERESIS:
        return 0.0
    return (g.bias + w[0] * p[0] + w[1] * p[1] + w[2] * p[2] + w[3] * p[3] + w[4] * p[4]
            + w[5] * p[5] + w[6] * p[6] + w[7] * p[7])


@compiled
def feedforward_step(g: FeedforwardGains, plays: Plays, z: float, reference: ReferencePoint,
                     dx: float, dt: float) -> tuple[Plays, float, float]:
    """One sample of the feedforward.

    Parameters
    ----------
    g : FeedforwardGains
        The gains.
    plays : Plays
        The play operators' outputs before [m].
    z : float
        The bristle deflection before [m].
    reference : ReferencePoint
        xm [m], xm' [m/s], xm'' [m/s^2]; the plays (H2) take it ``lead`` ahead.
    dx : float
        The measured move over the sample [m].
    dt : float
        The sample's duration [s].

    Returns
    -------
    plays : Plays
        After the sample [m].
    z : float
        After the sample (H4) [m].
    u_ff : float
        Eq. (H1) or (H3) [V].
    """
    plays = plays_of(plays, extrapolated(reference, g.lead).position, g.radius)
    z, rate = bristle_step(g, z, dx, dt)
    return plays, z, feedforward_command(g, plays, z, rate)


@compiled
def feedforward_at(g: FeedforwardGains, plays: Plays, z: float, velocity: float) -> float:
    """u_ff [V] of the state as it is, the stage moving at ``velocity`` [m/s]."""
    return feedforward_command(g, plays, z, bristle_rate(g, z, velocity))


@compiled
def bristle_trajectory(g: FeedforwardGains, velocity: np.ndarray,
                       dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (H4) along a record, from z = 0.

    Parameters
    ----------
    g : FeedforwardGains
        The gains.
    velocity : np.ndarray
        The velocity at each sample [m/s].
    dt : float
        The sample period [s].

    Returns
    -------
    z : np.ndarray
        The bristle deflection [m].
    rate : np.ndarray
        Its rate [m/s].
    """
    z, rate = np.zeros(velocity.size), np.zeros(velocity.size)
    for k in range(1, velocity.size):
        z[k], rate[k] = bristle_step(g, z[k - 1], velocity[k] * dt, dt)
    return z, rate
