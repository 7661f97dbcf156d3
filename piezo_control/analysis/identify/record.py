"""Every fit of `piezo identify` on the section of an identification record made for it: eq. (10)
on the first fast one, the feedforwards on the longest slow one; the last fast one is the
resonance's (piezo_control.analysis.frequency_response.identify_resonance).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import NamedTuple

import numpy as np

from piezo_control.analysis.identify.dynamics import Identification, fit
from piezo_control.analysis.identify.friction import LuGreFit, fit_lugre
from piezo_control.analysis.identify.hysteresis import HysteresisFit, fit_hysteresis
from piezo_control.analysis.identify.sections import RecordSection, record_sections
from piezo_control.analysis.identify.signals import (
    DEFAULT_WINDOW,
    record_signals,
    steady_samples,
)


class CommandedSamples(NamedTuple):
    """The part of a recorded run the fits take (:func:`commanded_samples`)."""

    keep: slice  # from the first sample whose command is known to the last
    command: np.ndarray  # [V] of those samples, none unknown
    filled: int  # samples inside whose command was unknown, given the next known one


def commanded_samples(command: np.ndarray) -> CommandedSamples:
    """The samples from the first to the last whose held command is known. A recorder may hear
    the first samples before the first command, and the last sample's is never known; inside,
    a sample's command is unknown where the sample after it (whose ``effort`` tells it) is
    missing from the bag: it takes the next known command, and the feedforward fits leave the
    samples around such a gap out (steady_samples).

    Parameters
    ----------
    command : numpy.ndarray
        Each sample's held command [V], NaN where unknown.

    Returns
    -------
    CommandedSamples

    Raises
    ------
    ValueError
        Fewer than two samples with a known command.
    """
    known = np.flatnonzero(np.isfinite(command))
    if known.size < 2:
        raise ValueError(f"a command is known for {known.size} of its {command.size} samples")
    keep = slice(int(known[0]), int(known[-1]) + 1)
    part = command[keep]
    unknown = ~np.isfinite(part)
    if unknown.any():
        following = np.minimum.accumulate(np.where(unknown, part.size, np.arange(part.size))
                                          [::-1])[::-1]
        part = part[following]
    return CommandedSamples(keep, part, int(unknown.sum()))


FEEDFORWARD_SKIP = 1.0  # [s] of a section left out of the feedforward fits: plays, z from 0
HELD_OUT = 1.0  # [s] at the end of the feedforward section that its fits only compare on


@dataclass(frozen=True)
class RecordFit:
    """What `piezo identify` fits to a record, and on which of its sections: eq. (10) on the
    first fast one, the feedforwards on the longest slow one, the resonance on the last fast
    one; a record of one section (no rests) is fitted whole. The feedforwards are fitted on
    that section's steady samples (steady_samples: not while the stage rings after a late
    command) but for its last HELD_OUT s, where both are compared (their ``held_out_rms``).
    ``refused``: why a feedforward could not be fitted. ``held_share``: of the feedforward
    section's steps, those that held the command of the step before (through the nodes, a
    command that came late). ``steady_share``: of its samples, those the fits could take.

    Parameters
    ----------
    dynamics : Identification
        Eq. (10).
    hysteresis : HysteresisFit or None
        Eq. (H1); None if refused.
    lugre : LuGreFit or None
        Eq. (H3)-(H4); None if refused.
    sections : dict of str to RecordSection
        The ``dynamics``, ``feedforward`` and ``resonance`` sections.
    refused : dict of str to str
        ``hysteresis`` or ``lugre``: why it could not be fitted.
    held_share : float
        In [0, 1].
    steady_share : float
        In [0, 1].
    """

    dynamics: Identification
    hysteresis: HysteresisFit | None
    lugre: LuGreFit | None
    sections: dict[str, RecordSection]  # dynamics, feedforward, resonance
    refused: dict[str, str]  # hysteresis, lugre -> why
    held_share: float
    steady_share: float = 1.0


def fit_record(time: np.ndarray, x1: np.ndarray, u: np.ndarray, radius: float,
               window: int = DEFAULT_WINDOW) -> RecordFit:
    """Every fit of `piezo identify` on the sections of the record that suit it (RecordFit);
    ``radius`` [m] of eq. (H1)'s plays.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    x1 : numpy.ndarray
        The displacement at each [m].
    u : numpy.ndarray
        The command at each, held over the period after it [V].
    radius : float
        r [m] of eq. (H1)'s plays.
    window : int, optional
        The Savitzky-Golay filter's length [samples], odd; DEFAULT_WINDOW by default.

    Returns
    -------
    RecordFit
    """
    found = record_sections(time, u)
    whole = RecordSection(0, u.size, False)
    fast = [section for section in found if not section.slow] or [whole]
    slow = [section for section in found if section.slow]
    chosen = {"dynamics": fast[0], "resonance": fast[-1],
              "feedforward": max(slow, key=lambda s: s.stop - s.start) if slow else whole}
    if len(found) == 1:
        chosen = dict.fromkeys(chosen, whole)
    dynamics = fit(*chosen["dynamics"].of(time, x1, u), window)
    t, x, command = chosen["feedforward"].of(time, x1, u)
    skip = int(t.searchsorted(t[0] + FEEDFORWARD_SKIP))
    steady = steady_samples(t, command, window)
    held_out = np.zeros(t.size, dtype=bool)
    if t[-1] - t[0] >= FEEDFORWARD_SKIP + 3 * HELD_OUT:  # else all of it is fitted
        held_out[t.searchsorted(t[-1] - HELD_OUT):] = True
    use, compare = steady & ~held_out, steady & held_out
    compare[-window:] = False  # the filter's end
    hysteresis = lugre = None
    refused = {}
    try:
        hysteresis = fit_hysteresis(x, command, radius, skip=skip, use=use)
        hysteresis = replace(hysteresis, held_out_rms=_rms(hysteresis.command(x), command,
                                                           compare))
    except ValueError as error:
        refused["hysteresis"] = str(error)
    try:
        lugre = fit_lugre(t, x, command, window, skip=skip, use=use)
        lugre = replace(lugre, held_out_rms=_rms(lugre.command(t, x, window),
                                                 record_signals(t, x, command, window)[2],
                                                 compare))
    except ValueError as error:
        refused["lugre"] = str(error)
    held = float(np.mean(np.diff(command) == 0.0))
    return RecordFit(dynamics, hysteresis, lugre, chosen, refused, held,
                     float(np.mean(steady[skip:])))


def _rms(predicted: np.ndarray, target: np.ndarray, where: np.ndarray) -> float:
    """RMS of predicted - target at ``where`` [V]; NaN if nowhere."""
    return float(np.sqrt(np.mean((predicted - target)[where] ** 2))) if where.any() else math.nan
