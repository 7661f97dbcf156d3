"""The inverse Prandtl-Ishlinskii feedforward eq. (H1)-(H2) (piezo_control.control.feedforward)
fitted to an open-loop record: u by least squares on the play operators of the displacement,
u = b + sum_i w_i P_{i r}[x1].
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class HysteresisFit:
    """The inverse Prandtl-Ishlinskii feedforward of eq. (H1) fitted to a record.

    Parameters
    ----------
    radius : float
        r [m]: play operator i has radius i r.
    bias : float
        [V].
    weights : tuple of float
        [V/m], one per play.
    fit_rms : float
        Of the command [V].
    command_rms : float
        Of the command fitted [V]; NaN if not given.
    held_out_rms : float
        Of the command on samples held out of the fit [V] (fit_record); NaN if none.
    """

    radius: float  # [m], r: play operator i has radius i r
    bias: float  # [V]
    weights: tuple[float, ...]  # [V/m]
    fit_rms: float  # [V], of the command
    command_rms: float = math.nan  # [V], of the command fitted
    held_out_rms: float = math.nan  # [V], on the samples held out

    def parameters(self) -> dict[str, float]:
        """The controller's feedforward parameters (feedforward itself left as it is).

        Returns
        -------
        dict of str to float
            ``feedforward_radius``, ``feedforward_bias`` and ``feedforward_weight_<i>``, SI
            units.
        """
        return {"feedforward_radius": self.radius, "feedforward_bias": self.bias,
                **{f"feedforward_weight_{i}": w for i, w in enumerate(self.weights)}}

    def command(self, x1: np.ndarray) -> np.ndarray:
        """Eq. (H1) along a record of displacements x1 [m] (the plays from 0): the command [V]."""
        return play_outputs(x1, self.radius) @ np.array(self.weights) + self.bias


def play_outputs(x: np.ndarray, radius: float) -> np.ndarray:
    """(samples, PLAYS): P_{i r}[x] of eq. (H2) for i = 0..PLAYS-1, each starting at 0.

    Parameters
    ----------
    x : numpy.ndarray
        The displacement at each sample [m].
    radius : float
        r [m].

    Returns
    -------
    numpy.ndarray
        Each play's output at each sample [m].
    """
    from piezo_control.control.feedforward import PLAYS

    radii = radius * np.arange(PLAYS)
    out = np.empty((x.size, PLAYS))
    previous = np.zeros(PLAYS)
    for k, value in enumerate(x):
        previous = np.minimum(np.maximum(previous, value - radii), value + radii)
        out[k] = previous
    return out


def fit_hysteresis(x1: np.ndarray, u: np.ndarray, radius: float, skip: int = 0,
                   use: np.ndarray | None = None) -> HysteresisFit:
    """Least squares of eq. (H1): u on the play operators of the displacement x1 [m], the first
    ``skip`` samples (the plays' start from 0) left out. ValueError if the inverse it gives is
    not monotone (a cumulative sum of the weights <= 0: the record does not excite the
    hysteresis loop, or its radius does not fit it).

    Parameters
    ----------
    x1 : numpy.ndarray
        The displacement at each sample [m].
    u : numpy.ndarray
        The command at each [V].
    radius : float
        r [m] of the plays.
    skip : int, optional
        Samples left out at the start; 0 by default.
    use : numpy.ndarray of bool, optional
        Which samples the fit takes (steady_samples, less a part held out); None: all.

    Returns
    -------
    HysteresisFit

    Raises
    ------
    ValueError
        The inverse is not monotone.
    """
    rows = (np.arange(x1.size) >= skip) & (True if use is None else use)
    design = np.column_stack([play_outputs(x1, radius), np.ones_like(x1)])
    coef, *_ = np.linalg.lstsq(design[rows], u[rows], rcond=None)
    weights = coef[:-1]
    if not np.all(np.cumsum(weights) > 0.0):
        raise ValueError(f"the fitted inverse is not monotone (weights {weights.round(1)} V/m):"
                         " the record must sweep the hysteresis loop")
    return HysteresisFit(radius, float(coef[-1]), tuple(float(w) for w in weights),
                         float(np.sqrt(np.mean((design[rows] @ coef - u[rows]) ** 2))),
                         float(np.sqrt(np.mean(u[rows] ** 2))))
