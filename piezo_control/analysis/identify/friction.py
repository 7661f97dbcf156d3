"""The LuGre friction feedforward eq. (H3)-(H4) (piezo_control.control.feedforward) fitted to
an open-loop record: u = b + a x2' + c x2 + k x1 + s0 z + s1 z', linear in those for a given
shape of z (the presliding length fc/s0, fs/fc and vs), which a grid searches. z follows the
measured moves x1_k - x1_k-1, as the controller's (H4) does: a velocity filtered over several
samples would lose the path of a ringing stage, and z with it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from piezo_control.analysis.identify.signals import DEFAULT_WINDOW, record_signals

if TYPE_CHECKING:
    from piezo_control.control.feedforward import FeedforwardGains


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
    bias, inertia, damping, spring : float
        The rest of the command's model: b [V], a [V s^2/m], c [V s/m], k [V/m].
    command_rms : float
        Of the command fitted [V]; NaN if not given.
    held_out_rms : float
        Of the command on samples held out of the fit [V] (fit_record); NaN if none.
    """

    bristle_stiffness: float  # s0 [V/m]
    bristle_damping: float  # s1 [V s/m]
    coulomb: float  # fc [V]
    stiction: float  # fs [V]
    stribeck_velocity: float  # vs [m/s]
    fit_rms: float  # [V], of the command
    bias: float = 0.0  # b [V]
    inertia: float = 0.0  # a [V s^2/m]
    damping: float = 0.0  # c [V s/m]
    spring: float = 0.0  # k [V/m]
    command_rms: float = math.nan  # [V], of the command fitted
    held_out_rms: float = math.nan  # [V], on the samples held out

    def parameters(self) -> dict[str, float]:
        """The controller's feedforward parameters: ``feedforward_<field>``, SI units."""
        return {f"feedforward_{name}": getattr(self, name) for name in (
            "bristle_stiffness", "bristle_damping", "coulomb", "stiction", "stribeck_velocity")}

    def command(self, time: np.ndarray, x1: np.ndarray,
                window: int = DEFAULT_WINDOW) -> np.ndarray:
        """The command [V] this fit gives around each sample of a record (z from 0 at its
        start): the whole model, the stage's linear part with the friction.

        Parameters
        ----------
        time : numpy.ndarray
            The sample times [s].
        x1 : numpy.ndarray
            The displacement at each [m].
        window : int, optional
            The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.

        Returns
        -------
        numpy.ndarray
            The command around each sample [V], as record_signals' u_mid.
        """
        from piezo_control.control.feedforward import FeedforwardGains

        x2, accel, _ = record_signals(time, x1, np.zeros_like(x1), window)
        gains = FeedforwardGains(0, 0.0, 0.0, 0.0, (0.0,) * 8, (
            self.bristle_stiffness, self.bristle_damping, self.coulomb, self.stiction,
            self.stribeck_velocity))
        z, rate = _bristles(gains, time, x1)
        return (self.bias + self.inertia * accel + self.damping * x2 + self.spring * x1
                + self.bristle_stiffness * z + self.bristle_damping * rate)


PRESLIDING = np.geomspace(1e-6, 1e-4, 21)  # [m], fc / s0
STICTION_RATIO = np.linspace(1.0, 2.0, 11)  # fs / fc
STRIBECK = np.geomspace(1e-5, 1e-2, 13)  # [m/s]


def _bristles(gains: FeedforwardGains, time: np.ndarray,
              x1: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Eq. (H4) along the record's measured moves, from z = 0: z [m] and z' [m/s]."""
    from piezo_control.control.feedforward import bristle_trajectory

    dt = float(np.median(np.diff(time)))
    return bristle_trajectory(gains, np.concatenate([[0.0], np.diff(x1) / dt]), dt)


class _LeastSquares:
    """Least squares of a target on fixed columns and two that change: the normal equations,
    the fixed columns' part computed once, scaled to unit diagonal (the fit's inner loop, a
    tenth of lstsq's time on the whole design)."""

    def __init__(self, fixed: np.ndarray, target: np.ndarray) -> None:
        self.fixed, self.target = fixed, target
        self.gram, self.moments = fixed.T @ fixed, fixed.T @ target
        self.power = float(target @ target)

    def solve(self, columns: np.ndarray) -> tuple[float, np.ndarray]:
        """(RMS of the residual, coefficients: the fixed columns' then ``columns``')."""
        cross = self.fixed.T @ columns
        gram = np.block([[self.gram, cross], [cross.T, columns.T @ columns]])
        moments = np.concatenate([self.moments, columns.T @ self.target])
        scale = np.sqrt(np.diag(gram))
        scale[scale == 0.0] = 1.0
        coef = np.linalg.lstsq(gram / np.outer(scale, scale), moments / scale,
                               rcond=None)[0] / scale
        power = self.power - 2.0 * coef @ moments + coef @ gram @ coef
        return math.sqrt(max(power, 0.0) / self.target.size), coef


def fit_lugre(time: np.ndarray, x1: np.ndarray, u: np.ndarray, window: int = DEFAULT_WINDOW,
              skip: int = 0, use: np.ndarray | None = None) -> LuGreFit:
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
    use : numpy.ndarray of bool, optional
        Which samples the fit takes (steady_samples, less a part held out); None: all.

    Returns
    -------
    LuGreFit

    Raises
    ------
    ValueError
        No shape of z gives a friction that opposes the motion.
    """
    from scipy.optimize import minimize

    from piezo_control.control.feedforward import FeedforwardGains

    x2, accel, u_mid = record_signals(time, x1, u, window)
    inside = np.zeros(x1.size, dtype=bool)
    inside[max(window, skip):-window] = True  # the filter's ends are extrapolations
    rows = inside & (True if use is None else use)
    u_mid = u_mid[rows]
    least_squares = _LeastSquares(np.column_stack([np.ones_like(x1), accel, x2, x1])[rows], u_mid)

    def solve(shape: np.ndarray) -> tuple[float, np.ndarray]:
        """(RMS [V], coefficients) for shape = (log presliding length, fs / fc, log vs)."""
        length, ratio, vs = math.exp(shape[0]), shape[1], math.exp(shape[2])
        if ratio < 1.0:
            return math.inf, np.zeros(6)
        # fc = 1: z / length is the friction over fc, so its coefficient is fc itself
        gains = FeedforwardGains(0, 0.0, 0.0, 0.0, (0.0,) * 8, (1.0 / length, 0.0, 1.0, ratio, vs))
        z, rate = _bristles(gains, time, x1)
        rms, coef = least_squares.solve(np.column_stack([z / length, rate])[rows])
        return (math.inf if coef[4] <= 0.0 else rms), coef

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
                    math.exp(shape[2]), rms, *(float(c) for c in coef[:4]),
                    command_rms=float(np.sqrt(np.mean(u_mid**2))))
