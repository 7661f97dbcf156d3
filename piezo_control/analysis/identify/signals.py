"""x2 and x2' of an open-loop record, and the command as the stage answers it around each
sample: what the fits of eq. (10) and of the friction feedforward regress on.

x2 and x2' come from a Savitzky-Golay filter (local cubic over ``window`` samples,
non-causal: this is batch identification).
"""

from __future__ import annotations

import numpy as np

DEFAULT_WINDOW = 7  # samples: passes the chirp up to 150 Hz, smooths the A/D steps


def record_signals(time: np.ndarray, x1: np.ndarray, u: np.ndarray,
                   window: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """x2 and x2' of a record from a Savitzky-Golay filter (local cubic over ``window``
    samples), and the command as the stage answers it around each sample: u_k is held over
    [t_k, t_k+1), so around t_k the mean of u_k-1 and u_k.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int
        The filter's length [samples], odd.

    Returns
    -------
    x2, accel, u_mid : numpy.ndarray
        x2 [m/s], x2' [m/s^2] and the command around each sample [V].
    """
    from scipy.signal import savgol_filter

    dt = float(np.median(np.diff(time)))
    x2 = savgol_filter(x1, window, 3, deriv=1, delta=dt)
    accel = savgol_filter(x1, window, 3, deriv=2, delta=dt)
    return x2, accel, np.concatenate([u[:1], 0.5 * (u[1:] + u[:-1])])


IRREGULAR_STEP = 0.25  # |u_k+1 - 2 u_k + u_k-1| above this share of the RMS step: a kink
RING_DOWN = 0.01  # [s] after a kink of the command left out: a decay time of px300's mode


def steady_samples(time: np.ndarray, u: np.ndarray, window: int,
                   ring_down: float = RING_DOWN) -> np.ndarray:
    """Which samples a fit of the slow motion may take: none within ``ring_down`` after a kink
    of the command (through the nodes, a late command: the plant held the one before, then the
    program jumped on), none whose filter window spans a gap in the stamps.

    A kink excites the stage's mode, whose ringing neither the Savitzky-Golay filter's x2' (it
    passes up to about 150 Hz at 1 kHz) nor a rate-independent model follows: fitted, it biases
    the friction (a late command lags the motion, so its error has the sign of x2).

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    window : int
        The Savitzky-Golay filter's length [samples], odd.
    ring_down : float, optional
        [s] left out after each kink; RING_DOWN by default.

    Returns
    -------
    numpy.ndarray of bool
        True where the sample may be fitted.
    """
    dt = float(np.median(np.diff(time)))
    keep = np.ones(u.size, dtype=bool)
    steps = np.diff(u)
    kinks = np.flatnonzero(np.abs(np.diff(steps)) > IRREGULAR_STEP * np.sqrt(np.mean(steps**2)))
    gaps = np.flatnonzero(np.diff(time) > 1.5 * dt)
    length = max(1, round(ring_down / dt))
    for k in kinks + 1:
        keep[k:k + length] = False
    for k in gaps:
        keep[max(k - window, 0):k + window + 1] = False
    return keep
