"""Limits of a value, compiled: the one clamp of the controller's output limits and the
converters' ranges."""

from __future__ import annotations

from piezo_control.numerics.jit import compiled


@compiled
def clamp(value: float, low: float, high: float) -> float:
    """value limited to [low, high]; NaN stays NaN.

    Parameters
    ----------
    value : float
        The value, in any unit.
    low, high : float
        The limits, in the unit of ``value``; ``low <= high``.

    Returns
    -------
    float
        ``low`` below it, ``high`` above it, else ``value`` (NaN for NaN).
    """
    return low if value < low else high if value > high else value
