"""Tracking metrics over a window of a run; the demo, the tests and the analysis share them."""

from __future__ import annotations

import numpy as np


def window(time: np.ndarray, start: float, end: float | None = None) -> np.ndarray:
    """Boolean mask of the samples with start <= t (< end)."""
    mask = time >= start
    if end is not None:
        mask &= time < end
    return mask


def rms(values: np.ndarray) -> float:
    """Root mean square; NaN for an empty window."""
    return float(np.sqrt(np.mean(np.square(values)))) if values.size else float("nan")


def max_abs(values: np.ndarray) -> float:
    return float(np.max(np.abs(values))) if values.size else float("nan")
