"""The learning's design from the identified loop (rule 2 of piezo_control.tuning.design): the
learning filter (L4) inverting the peak of T, the law's reference to the position, the lead in
whole samples, and Q's highest cutoff at which the repetitive update (L3) converges, rho <=
1 - CONVERGENCE_MARGIN, at the command delay the record shows (IdentifiedStage.delay) and every
later one of DELAYS, on every corner of the mode."""

from __future__ import annotations

import itertools
import math
from dataclasses import dataclass

import numpy as np

from piezo_control.tuning import loop
from piezo_control.tuning.loop import DELAYS, corner_modes, nominal_mode
from piezo_control.tuning.model import IdentifiedStage

CONVERGENCE_MARGIN = 0.1  # rho <= 1 - this on every corner
CUTOFFS = np.geomspace(40.0, 450.0, 40)  # [Hz], Q's candidates
LEADS = (0, 1, 2, 3)  # [samples] the learning's lead candidates
TOP_CUTOFF = 1.35  # x the mode: Q ends at about it, where L's phase turns (docs/control.md)


@dataclass(frozen=True)
class Learning:
    """The learning's design.

    Parameters
    ----------
    lead : int
        [samples].
    filter_frequency, filter_damping : float
        f_L [Hz], zeta_L of (L4).
    cutoff : float
        Q's [Hz].
    gain : float
        gamma.
    convergence : dict of int to float
        max rho at each command delay [samples].
    delays : tuple of int
        The command delays [samples] it was designed convergent at.
    """

    lead: int
    filter_frequency: float
    filter_damping: float
    cutoff: float
    gain: float
    convergence: dict[int, float]
    delays: tuple[int, ...] = ()


def design_learning(stage: IdentifiedStage, law: loop.Law, gain: float = 0.45,
                    delays: tuple[int, ...] | None = None) -> Learning:
    """Rule 2: (L4) inverting T's peak, the lead, Q's highest cutoff convergent at ``delays``
    (by default the record's delay and every later one of DELAYS)."""
    mode = nominal_mode(stage)
    f, z = loop.unit_circle(stage.period, 800)
    nominal = np.abs(loop.tracking(mode, law, z, stage.delay))
    # every corner at the record's delay and every later one where its linear loop is stable:
    # the update must converge late as on time (where the linear loop is not stable, the
    # friction's damping holds it, and bounded_late checks it)
    if delays is None:
        delays = tuple(d for d in DELAYS if d >= stage.delay)
    closed = [loop.tracking(m, law, z, d) for m in corner_modes(mode) for d in delays
              if loop.stable(m, law, d)]
    peak = int(np.argmax(nominal))
    f_peak = float(f[peak])
    zeta_peak = min(max(0.5 / float(nominal[peak]), 0.02), 1.0)
    cutoffs = CUTOFFS[CUTOFFS <= TOP_CUTOFF * stage.frequency]
    q = np.array([loop.q_filter(f, stage.period, cutoff) for cutoff in cutoffs])
    best: tuple[float, Learning] | None = None
    for lead, f_scale, zeta_scale in itertools.product(LEADS, (0.9, 1.0, 1.1),
                                                       (1.0, 2.0, 3.0)):
        f_l, zeta_l = f_peak * f_scale, min(zeta_peak * zeta_scale, 5.0)
        # rho without Q on the worst corner, then with each cutoff's Q
        bare = np.max([loop.convergence(f, t, stage.period, gain, lead, 0.0, f_l, zeta_l)
                       for t in closed], axis=0)
        rho = np.max(q * bare, axis=1)
        # the highest cutoff below which every one converges
        failing = np.flatnonzero(rho > 1.0 - CONVERGENCE_MARGIN)
        top = (failing[0] if failing.size else cutoffs.size) - 1
        if top >= 0 and (best is None or cutoffs[top] > best[0]):
            best = (float(cutoffs[top]), Learning(lead, f_l, zeta_l, float(cutoffs[top]), gain,
                                                  {}, delays))
    if best is None:
        return Learning(1, 0.0, 0.0, float(CUTOFFS[0]), gain, {}, delays)
    return best[1]


def learning_convergence(stage: IdentifiedStage, law: loop.Law,
                         learning: Learning) -> dict[int, float]:
    """max rho of the learning at each command delay of DELAYS, over the corners of CORNERS
    and half the damping where the linear loop is stable at that delay (NaN: none is)."""
    f, z = loop.unit_circle(stage.period, 800)
    result = {}
    for d in DELAYS:
        rho = [float(np.max(loop.convergence(
            f, loop.tracking(m, law, z, d), stage.period, learning.gain, learning.lead,
            learning.cutoff, learning.filter_frequency, learning.filter_damping)))
            for m in corner_modes(nominal_mode(stage)) if loop.stable(m, law, d)]
        result[d] = max(rho, default=math.nan)
    return result
