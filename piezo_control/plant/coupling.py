"""The coupling of a stage of several axes: each axis's sensor reads its own actuator's
displacement plus the parasitic motion of the others (eq. (C1)-(C2)).

With x_j the displacement axis j's own model makes (from its sensor's zero) and m_i what axis
i's sensor reads:

    m_i = x_i + sum_{j != i} C_ij q_ij                                               (C1)
    q_ij'' + 2 zeta w q_ij' + w^2 q_ij = w^2 x_j,  w = 2 pi f_c                       (C2)

C is the static cross-coupling matrix (unit diagonal; the off-diagonal 1-3 % of a flexure
stage's parasitic motion) and (C2) the coupled mode every parasitic motion passes through, of
unit static gain: below f_c the coupling is C, near it the mode amplifies it by about
1 / (2 zeta). f_c = inf is a static coupling. (C2) is solved exactly over each period with x_j
the ramp between its values at the period's ends (the free response by
piezo_control.plant.models.mechanics.mode_step, plus the ramp's particular solution): a sine of
x_j at f passes sinc^2(f T) of it (0.74 at 300 Hz sampled at 1 kHz).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.mechanics import mode_step


@dataclass(frozen=True)
class Coupling:
    """Eq. (C1)-(C2)'s constants.

    Parameters
    ----------
    matrix : tuple of tuple of float
        C, n x n with a unit diagonal: row i the parasitic motion of the axes on axis i.
    mode_frequency : float, optional
        f_c of (C2) [Hz]; inf (the default): static.
    mode_damping : float, optional
        zeta of (C2), in (0, 1).
    """

    matrix: tuple[tuple[float, ...], ...]
    mode_frequency: float = math.inf  # [Hz]
    mode_damping: float = 0.05

    def __post_init__(self) -> None:
        c = np.asarray(self.matrix, dtype=float)
        if c.ndim != 2 or c.shape[0] != c.shape[1] or not np.all(np.isfinite(c)):
            raise ValueError(f"the coupling matrix must be square and finite, got {self.matrix}")
        if not np.all(np.diag(c) == 1.0):
            raise ValueError("the coupling matrix's diagonal must be 1 (each axis its own)")
        if not self.mode_frequency > 0.0 or not 0.0 < self.mode_damping < 1.0:
            raise ValueError("the coupled mode needs f_c > 0 and 0 < zeta < 1")

    @property
    def axes(self) -> int:
        """n, the axes coupled."""
        return len(self.matrix)

    @property
    def array(self) -> np.ndarray:
        """C as an n x n array."""
        return np.asarray(self.matrix, dtype=float)


@compiled
def coupled_modes(matrix: np.ndarray, frequency: float, damping: float, modes: np.ndarray,
                  before: np.ndarray, after: np.ndarray, period: float) -> None:
    """Advance each q_ij of (C2) over ``period`` [s] in place (``modes[i, j]`` = (q, q')), the
    own displacements going from ``before`` to ``after`` [m]; static (f_c = inf): q = x_j."""
    n = matrix.shape[0]
    for i in range(n):
        for j in range(n):
            if i == j or matrix[i, j] == 0.0:
                continue
            if math.isinf(frequency):
                modes[i, j, 0], modes[i, j, 1] = after[j], 0.0
                continue
            # x_j a ramp over the period: q = q_p + d, q_p = x_j - 2 zeta slope / w, d free
            w = 2.0 * math.pi * frequency
            slope = (after[j] - before[j]) / period
            lag = 2.0 * damping * slope / w
            d, dv = mode_step(1.0, w * w, 2.0 * damping * w, modes[i, j, 0] - before[j] + lag,
                              modes[i, j, 1] - slope, 0.0, period)
            modes[i, j, 0], modes[i, j, 1] = after[j] - lag + d, slope + dv


@compiled
def sensed(matrix: np.ndarray, modes: np.ndarray, own: np.ndarray, out: np.ndarray) -> None:
    """(C1): into ``out[i]`` the position axis i's sensor sees [m], ``own[i]`` (its own, absolute
    or from the sensor's zero) plus the modes' parasitic motion."""
    n = matrix.shape[0]
    for i in range(n):
        total = own[i]
        for j in range(n):
            if i != j:
                total += matrix[i, j] * modes[i, j, 0]
        out[i] = total
