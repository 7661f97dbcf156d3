"""Hysteresis feedforward: an inverse Prandtl-Ishlinskii model of the stage, eq. (H1)-(H2).

The command the stage needs to follow xm is modelled directly (the inverse fitted, not the
forward model inverted) as a weighted sum of play operators of the reference taken ``lead``
ahead for the stage's lag:

    u_ff = b + sum_i w_i P_{r_i}[xm](t + lead),   r_i = i r,  i = 0..PLAYS-1        (H1)
    P_r[x]_k = min(max(P_r[x]_{k-1}, x_k - r), x_k + r)                            (H2)

(P_0 is the identity). :func:`piezo_control.core.identify.fit_hysteresis` fits b and w from an
open-loop record. The weights' cumulative sums stay positive for a monotone inverse. Under the
adaptive law, whose eq. (15) already feeds forward its spring term theta1_initial/ke_initial
xm, that much is taken off w_0. The feedforward is added inside the law's clamp and
anti-windup (:mod:`piezo_control.core.controller`).
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum
from typing import NamedTuple

from piezo_control.core.parameters import BIG, Config, parameter
from piezo_sim.jit import compiled

PLAYS = 8
Plays = tuple[float, float, float, float, float, float, float, float]


class Feedforward(StrEnum):
    """What is added to the law's command (parameter ``feedforward``)."""

    NONE = "none"
    HYSTERESIS = "hysteresis"  # eq. (H1)-(H2)


def _weight(i: int) -> float:
    return parameter(0.0, "V/m", f"w_{i} of eq. (H1): weight of the play operator of radius"
                     f" {i} r", -BIG, BIG)


@dataclass(frozen=True)
class FeedforwardConfig(Config):
    feedforward: Feedforward = parameter(
        Feedforward.NONE, "", "feedforward added to the law's command: none, or hysteresis (an"
        " inverse Prandtl-Ishlinskii model, eq. (H1)-(H2), fitted by piezo identify)")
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

    @property
    def weights(self) -> Plays:
        return tuple(getattr(self, f"feedforward_weight_{i}") for i in range(PLAYS))  # type: ignore[return-value]

    def gains(self, spring: float) -> FeedforwardGains:
        """``spring`` [V/m]: what the law feeds forward of xm itself, taken off w_0."""
        weights = self.weights
        return FeedforwardGains(self.feedforward is Feedforward.HYSTERESIS,
                                self.feedforward_radius, self.feedforward_lead,
                                self.feedforward_bias, (weights[0] - spring, *weights[1:]))


class FeedforwardGains(NamedTuple):
    on: bool
    radius: float  # [m]
    lead: float  # [s]
    bias: float  # [V]
    weights: Plays  # [V/m]


@compiled
def play(previous: float, x: float, radius: float) -> float:
    """The play operator of eq. (H2)."""
    return min(max(previous, x - radius), x + radius)


@compiled
def plays_of(p: Plays, x: float, r: float) -> Plays:
    """Every play operator of eq. (H1) one sample on, at x."""
    return (x, play(p[1], x, r), play(p[2], x, 2.0 * r), play(p[3], x, 3.0 * r),
            play(p[4], x, 4.0 * r), play(p[5], x, 5.0 * r), play(p[6], x, 6.0 * r),
            play(p[7], x, 7.0 * r))


@compiled
def hysteresis_feedforward(g: FeedforwardGains, p: Plays) -> float:
    """u_ff of eq. (H1) from the play operators' outputs; 0 when off."""
    if not g.on:
        return 0.0
    w = g.weights
    return (g.bias + w[0] * p[0] + w[1] * p[1] + w[2] * p[2] + w[3] * p[3] + w[4] * p[4]
            + w[5] * p[5] + w[6] * p[6] + w[7] * p[7])
