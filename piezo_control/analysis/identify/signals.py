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
