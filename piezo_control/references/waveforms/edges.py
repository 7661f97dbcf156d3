"""The quintic smoothstep E(s) = 10 s^3 - 15 s^4 + 6 s^5 of every smoothed edge, corner, fade
and approach, with its derivatives and its integral.

E's first and second derivatives vanish at both ends, so position, velocity and acceleration
are continuous across it: each square edge and each triangle corner follows it over
``edge_time`` seconds (the peak acceleration of a square edge is
5.77 * 2 * amplitude / edge_time^2).
"""

from __future__ import annotations

from piezo_control.numerics.jit import compiled


@compiled
def smoothstep(s: float) -> tuple[float, float, float]:
    """Quintic smoothstep E(s) and its first two derivatives, clamped outside [0, 1].

    Parameters
    ----------
    s : float
        The fraction of the edge travelled.

    Returns
    -------
    e, de, dde : float
        E(s), dE/ds and d2E/ds2.
    """
    if s <= 0.0:
        return 0.0, 0.0, 0.0
    if s >= 1.0:
        return 1.0, 0.0, 0.0
    s2 = s * s
    return (
        s2 * s * (10.0 - 15.0 * s + 6.0 * s2),
        30.0 * s2 * (1.0 - 2.0 * s + s2),
        60.0 * s * (1.0 - 3.0 * s + 2.0 * s2),
    )


@compiled
def smoothstep_integral(s: float) -> float:
    """Integral of E from 0 to s, for s in [0, 1]: s^6 - 3 s^5 + 2.5 s^4.

    Parameters
    ----------
    s : float
        In [0, 1].

    Returns
    -------
    float
        The integral.
    """
    # a float exponent: the C library's pow, as CPython's float ** int (numba would multiply)
    return s**4.0 * (2.5 - 3.0 * s + s * s)
