"""The LuGre friction feedforward eq. (H3)-(H4) (piezo_control.control.feedforward) fitted to
an open-loop record: u = b + a x2' + c x2 + k x1 + s0 z + s1 z', linear in those for a given
shape of z (the presliding length fc/s0, fs/fc and vs), which a grid searches.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from piezo_control.analysis.identify.signals import DEFAULT_WINDOW, record_signals


@dataclass(frozen=True)
class LuGreFit:
    """The LuGre friction feedforward of eq. (H3)-(H4) fitted to a record, in volts of command.

    Parameters
    ----------
    bristle_stiffness : float
        s0 [V/m].
    bristle_damping : float
        s1 [V s/m].
    coulomb : float
        fc [V].
    stiction : float
        fs [V].
    stribeck_velocity : float
        vs [m/s].
    fit_rms : float
        Of the command [V].
    """

    bristle_stiffness: float  # s0 [V/m]
    bristle_damping: float  # s1 [V s/m]
    coulomb: float  # fc [V]
    stiction: float  # fs [V]
    stribeck_velocity: float  # vs [m/s]
    fit_rms: float  # [V], of the command

    def parameters(self) -> dict[str, float]:
        """The controller's feedforward parameters: ``feedforward_<field>``, SI units."""
        return {f"feedforward_{name}": getattr(self, name) for name in (
            "bristle_stiffness", "bristle_damping", "coulomb", "stiction", "stribeck_velocity")}


PRESLIDING = np.geomspace(1e-6, 1e-4, 21)  # [m], fc / s0
STICTION_RATIO = np.linspace(1.0, 2.0, 11)  # fs / fc
STRIBECK = np.geomspace(1e-5, 1e-2, 13)  # [m/s]


def fit_lugre(time: np.ndarray, x1: np.ndarray, u: np.ndarray, window: int = DEFAULT_WINDOW,
              skip: int = 0) -> LuGreFit:
    """Least squares of eq. (H3)-(H4) with the stage's inertia, damping and spring, over the
    grid of z's shape (PRESLIDING, STICTION_RATIO, STRIBECK), then polished from the grid's
    best by Nelder-Mead; x2 and x2' from a Savitzky-Golay filter as in fit() (:mod:`.signals`).
    The record must sweep the velocity from 0 to the fastest the stage will move, both ways
    (slow sines of several amplitudes): a constant speed (a triangle) fits only g at that
    speed. ValueError if no shape gives a friction that opposes the motion.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int, optional
        The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.
    skip : int, optional
        Samples left out at the start; 0 by default.

    Returns
    -------
    LuGreFit

    Raises
    ------
    ValueError
        No shape of z gives a friction that opposes the motion.
    """
    from scipy.optimize import minimize

    from piezo_control.control.feedforward import FeedforwardGains, bristle_trajectory

    dt = float(np.median(np.diff(time)))
    x2, accel, u_mid = record_signals(time, x1, u, window)
    u_mid = u_mid[max(window, skip):-window]

    def solve(shape: np.ndarray) -> tuple[float, np.ndarray]:
        """(RMS [V], coefficients) for shape = (log presliding length, fs / fc, log vs)."""
        length, ratio, vs = math.exp(shape[0]), shape[1], math.exp(shape[2])
        if ratio < 1.0:
            return math.inf, np.zeros(6)
        # fc = 1: z / length is the friction over fc, so its coefficient is fc itself
        gains = FeedforwardGains(0, 0.0, 0.0, 0.0, (0.0,) * 8, (1.0 / length, 0.0, 1.0, ratio, vs))
        z, rate = bristle_trajectory(gains, x2, dt)
        design = np.column_stack([np.ones_like(x1), accel, x2, x1, z / length,
                                  rate])[max(window, skip):-window]
        coef, *_ = np.linalg.lstsq(design, u_mid, rcond=None)
        if coef[4] <= 0.0:
            return math.inf, coef
        return float(np.sqrt(np.mean((design @ coef - u_mid) ** 2))), coef

    grid = [np.array([math.log(length), ratio, math.log(vs)]) for length in PRESLIDING
            for ratio in STICTION_RATIO for vs in STRIBECK]
    start = min(grid, key=lambda shape: solve(shape)[0])
    if not math.isfinite(solve(start)[0]):
        raise ValueError("no LuGre friction fits the record: it must move the stage both ways")
    shape = minimize(lambda shape: solve(shape)[0], start, method="Nelder-Mead",
                     options={"xatol": 1e-3, "fatol": 1e-7}).x
    rms, coef = solve(shape)
    length, fc = math.exp(shape[0]), float(coef[4])
    return LuGreFit(fc / length, max(float(coef[5]), 0.0), fc, float(shape[1]) * fc,
                    math.exp(shape[2]), rms)
