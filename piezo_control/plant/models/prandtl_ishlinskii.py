"""Prandtl-Ishlinskii hysteresis: a weighted sum of play operators (Kuhnen & Janocha).

Kuhnen & Janocha (2001, "Inverse feedforward controller for complex hysteretic
nonlinearities in smart-material systems", Control Intell. Syst. 29(3), 74-83; Kuhnen 2003)
model the piezo's rate-independent hysteresis as

    e = w_0 u + sum_i w_i p_i,    i = 1 .. 9                                    (PI1)
    p_i = max(u - r_i, min(u + r_i, p_i^-))   (the play operator of threshold r_i) (PI2)

with p_i^- the play's previous output: each play follows u with a backlash of +/- r_i. On a
reversal every play holds, so the loop starts on the slope w_0 and steepens as the plays of
larger threshold are taken along. The centre line of a symmetric loop has the slope sum w_i.
The effective voltage e drives the mode (M1) of piezo_control.plant.models.mechanics. (PI2) is exact
for a voltage held over a period and changed in one jump (the play only compares), so the model has
no integration error of its own.
"""

from __future__ import annotations

from dataclasses import dataclass

from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.creep import Creep
from piezo_control.plant.models.mechanics import Mechanics

PLAYS = 9


@dataclass(frozen=True)
class PrandtlIshlinskii:
    """(PI1)-(PI2): the linear weight w_0, the plays' weights w_1..w_9 [V/V] and thresholds
    r_1..r_9 [V], the mode, optionally creep.

    Parameters
    ----------
    linear_weight : float
        w_0 [V/V], > 0.
    weights : tuple of 9 float
        w_1..w_9 [V/V], >= 0.
    thresholds : tuple of 9 float
        r_1..r_9 [V], > 0 and increasing.
    mechanics : Mechanics
        The mode (M1) that e drives.
    creep : Creep or None, optional
        (C1) on e; None: no creep.

    Raises
    ------
    ValueError
        Not nine plays, a weight out of range or thresholds not increasing.
    """

    linear_weight: float
    weights: tuple[float, ...]
    thresholds: tuple[float, ...]  # [V], increasing
    mechanics: Mechanics
    creep: Creep | None = None

    def __post_init__(self) -> None:
        if len(self.weights) != PLAYS or len(self.thresholds) != PLAYS:
            raise ValueError(f"the model has {PLAYS} plays: {PLAYS} weights and thresholds")
        if not self.linear_weight > 0.0 or not all(w >= 0.0 for w in self.weights):
            raise ValueError("the weights must be >= 0 and the linear weight > 0 (a loop that"
                             " rises with u)")
        if not all(a < b for a, b in zip((0.0, *self.thresholds), self.thresholds)):
            raise ValueError(f"thresholds must be > 0 and increasing, got {self.thresholds}")

    @property
    def centre_slope(self) -> float:
        """de/du of the loop's centre line: w_0 + sum w_i."""
        return self.linear_weight + sum(self.weights)


@compiled
def play(threshold: float, u: float, previous: float) -> float:
    """The play operator (PI2): the previous output, dragged to within ``threshold`` of u.

    Parameters
    ----------
    threshold : float
        r_i [V].
    u : float
        The actuator voltage [V].
    previous : float
        p_i^-, the play's previous output [V].

    Returns
    -------
    float
        p_i [V].
    """
    return max(u - threshold, min(u + threshold, previous))
