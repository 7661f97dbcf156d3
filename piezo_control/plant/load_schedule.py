"""The load schedule: steps of the external load F_L of eq. (5), each (TIME [s], FORCE [N]) from
TIME on, in the plant's ``load_schedule`` parameter as 'TIME:FORCE ...'.

The load over [t_k, t_k+1) is the one at the sample instant t_k = k T: the plant node applies
it at each tick (piezo_control.plant.runtime), the offline loop takes :func:`load_at` of
the sample times, and both decide with :func:`begun`.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import Any

import numpy as np

LoadSteps = Sequence[tuple[float, float]]  # (time [s], force [N]), time ordered

START_TOLERANCE = 1e-12  # [s] a step at TIME applies from the sample at TIME, rounding aside


def parse_load_schedule(text: str) -> list[tuple[float, float]]:
    """'0.5:10 1.5:0' -> [(0.5, 10.0), (1.5, 0.0)], the Scenario.load_steps form, time ordered;
    ValueError saying what is wrong.

    Parameters
    ----------
    text : str
        'TIME:FORCE ...' [s:N], space-separated; '' for none.

    Returns
    -------
    list of (float, float)
        (time [s], force [N]) of each step.

    Raises
    ------
    ValueError
        Not 'TIME:FORCE' pairs, a non-finite number, or times out of order.
    """
    try:
        steps = [(float(t), float(f)) for t, f in (item.split(":") for item in text.split())]
    except ValueError:
        raise ValueError(f"load_schedule must be 'TIME:FORCE ...', got {text!r}") from None
    if any(b[0] < a[0] for a, b in zip(steps, steps[1:])) or not all(
            math.isfinite(v) for step in steps for v in step):
        raise ValueError(f"load_schedule times must be finite and ordered, got {text!r}")
    return steps


def format_load_schedule(steps: LoadSteps) -> str:
    """The parameter text of ``steps``, exact (repr keeps every digit).

    Parameters
    ----------
    steps : sequence of (float, float)
        (time [s], force [N]) of each step.

    Returns
    -------
    str
        'TIME:FORCE ...', which :func:`parse_load_schedule` reads back as ``steps``.
    """
    return " ".join(f"{t!r}:{f!r}" for t, f in steps)


def begun(start: float, t: Any) -> Any:
    """Whether a step at ``start`` applies at time t [s] (t a float or an array of times).

    Parameters
    ----------
    start : float
        The step's time [s].
    t : float or numpy.ndarray
        The time(s) [s].

    Returns
    -------
    bool or numpy.ndarray of bool
        t >= start, within START_TOLERANCE.
    """
    return t >= start - START_TOLERANCE


def load_at(steps: LoadSteps, t: Any) -> Any:
    """The load [N] at time t [s] (t a float, or an array of times: the loads at each); 0
    before the first step.

    Parameters
    ----------
    steps : sequence of (float, float)
        (time [s], force [N]) of each step, time ordered.
    t : float or numpy.ndarray
        The time(s) [s].

    Returns
    -------
    float or numpy.ndarray
        The load F_L [N] at each time.
    """
    force: Any = 0.0
    for start, value in steps:
        force = np.where(begun(start, t), value, force)
    return force
