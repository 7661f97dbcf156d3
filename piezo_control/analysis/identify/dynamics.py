"""Least-squares fit of the control model eq. (10) to an open-loop record (`piezo identify`).

    x2' = KE u - [theta0 sgn(x2) + theta1 x1 + theta2 x2 + theta3]                (10)

On a stiff stage x2' is small beside theta1 x1 and the A/D's steps make its estimate noisy, so
eq. (10) is solved for the well-measured displacement and fitted as

    x1 = (KE u - theta0 sgn(x2) - theta2 x2 - theta3 - x2') / theta1,

linear in (KE, theta0, theta2, theta3, 1) / theta1, x2 and x2' from :mod:`.signals`. The
excitation must reach the resonance for theta1 and KE to separate (the ``dynamics`` section of
piezo_control.references.excitation). Quality is the RMS of the displacement fit and of a free run
of eq. (10) with the fitted values.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from piezo_control.analysis.identify.signals import DEFAULT_WINDOW, record_signals


@dataclass(frozen=True)
class Identification:
    """Eq. (10) fitted to a record.

    Parameters
    ----------
    ke : float
        KE [m/(s^2 V)].
    theta0 : float
        [m/s^2].
    theta1 : float
        [1/s^2].
    theta2 : float
        [1/s].
    theta3 : float
        [m/s^2].
    fit_rms : float
        Of the displacement fit [m].
    simulation_rms : float
        Of a free run of eq. (10) against the record [m].
    samples : int
        In the record.
    motion_rms : float
        Of the displacement about its mean [m]: what the RMS figures compare with; NaN if not
        given.
    """

    ke: float  # [m/(s^2 V)]
    theta0: float  # [m/s^2]
    theta1: float  # [1/s^2]
    theta2: float  # [1/s]
    theta3: float  # [m/s^2]
    fit_rms: float  # [m], displacement fit
    simulation_rms: float  # [m], free run of eq. (10) against the record
    samples: int
    motion_rms: float = math.nan  # [m], of the displacement about its mean

    def parameters(self) -> dict[str, float]:
        """The controller's initial-estimate parameters.

        Returns
        -------
        dict of str to float
            ``ke_initial`` .. ``theta3_initial``, SI units.
        """
        return {"ke_initial": self.ke, "theta0_initial": self.theta0,
                "theta1_initial": self.theta1, "theta2_initial": self.theta2,
                "theta3_initial": self.theta3}


def fit(time: np.ndarray, x1: np.ndarray, u: np.ndarray, window: int = DEFAULT_WINDOW,
        sgn_width: float = 1e-3) -> Identification:
    """Fit eq. (10); ``sgn_width`` [m/s] smooths sgn(x2) as the controller does.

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
    sgn_width : float, optional
        [m/s]; 0: sgn itself.

    Returns
    -------
    Identification
    """
    x2, accel, u_mid = record_signals(time, x1, u, window)
    sgn = np.clip(x2 / sgn_width, -1.0, 1.0) if sgn_width > 0 else np.sign(x2)
    design = np.column_stack([u_mid, -sgn, -x2, -np.ones_like(x1), -accel])
    keep = slice(window, -window)  # the filter's ends are extrapolations
    coef, *_ = np.linalg.lstsq(design[keep], x1[keep], rcond=None)
    theta1 = 1.0 / coef[4]
    ke, th0, th2, th3 = (float(c * theta1) for c in coef[:4])
    values = np.array([ke, th0, theta1, th2, th3])
    return Identification(
        ke=ke, theta0=th0, theta1=float(theta1), theta2=th2, theta3=th3,
        fit_rms=float(np.sqrt(np.mean((design[keep] @ coef - x1[keep]) ** 2))),
        simulation_rms=_free_run_rms(time, x1, u, values, sgn_width),
        samples=int(x1.size), motion_rms=float(np.std(x1)),
    )


def _free_run_rms(time: np.ndarray, x1: np.ndarray, u: np.ndarray, coef: np.ndarray,
                  sgn_width: float) -> float:
    """Simulate eq. (10) with the fitted values under the recorded command (semi-implicit
    Euler at the sample period, 10 sub-steps) and compare with the recorded displacement."""
    ke, th0, th1, th2, th3 = coef
    dt = float(np.median(np.diff(time))) / 10
    x, v = float(x1[0]), 0.0
    predicted = np.empty_like(x1)
    with np.errstate(over="ignore", invalid="ignore"):  # a run that diverges gives NaN
        for k, command in enumerate(u):
            predicted[k] = x
            for _ in range(10):
                sgn = (max(-1.0, min(1.0, v / sgn_width)) if sgn_width > 0
                       else math.copysign(1.0, v))
                v += dt * (ke * command - th0 * sgn - th1 * x - th2 * v - th3)
                x += dt * v  # with the new v: symplectic Euler, stable for the stiff spring
        return float(np.sqrt(np.mean((predicted - x1) ** 2)))
