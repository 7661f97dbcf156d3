"""Whether a designed loop stays bounded with its commands late, step by step on the identified
model (piezo_control.tuning.prediction.delayed_error) at every corner of mass, stiffness and
gain and with half the mode's damping: the design's rules 3 and 4
(piezo_control.tuning.design).
"""

from __future__ import annotations

import numpy as np

from piezo_control.plant.presets import Preset
from piezo_control.tuning.loop import CORNERS, DELAYS, LOW_DAMPING
from piezo_control.tuning.model import IdentifiedStage
from piezo_control.tuning.prediction import STANDARD, delayed_error

BOUNDED_LATE = 30e-6  # [m] RMS: the loop DELAYS[-1] samples late stays within learning_bound
GROWTH = 1.2  # and its error grows no more than this from second to second
LATE_DURATION = 4.0  # [s] of that run
# [s] of rule 4's run: the learning convergent on time alone ran away 3 samples late in the
# 5th-12th second on the design stages where it did (px300, seeds 0 and 9)
LONG_LATE_DURATION = 16.0
SETTLED = 4  # [s]: rule 4's growth is the last second's over this second's
SINE = STANDARD["sine +/-50 um 1 Hz"]


def late_presets(stage: IdentifiedStage) -> list[Preset]:
    """The identified model, on every corner of CORNERS and with LOW_DAMPING: where the loop
    must stay bounded with its commands late."""
    return [stage.preset()] + [stage.preset(mass, stiffness, gain)
                               for mass, stiffness, gain in CORNERS] + [
        stage.preset(damping=LOW_DAMPING)]


def bounded_everywhere(stage: IdentifiedStage, params: dict[str, object]) -> bool:
    """:func:`bounded_late` on each of :func:`late_presets`."""
    return all(bounded_late(preset, params, stage.period) for preset in late_presets(stage))


def bounded_late(preset: Preset, params: dict[str, object], period: float) -> bool:
    """The loop on ``preset`` with every command DELAYS[-1] samples late stays bounded on the
    +/-50 um sine: the RMS error of its last second below BOUNDED_LATE (the learning's bound;
    a runaway ends at the limits, 100 um off) and not above GROWTH x the second's before."""
    error = delayed_error(preset, params, SINE, LATE_DURATION, DELAYS[-1], period)
    second = round(1.0 / period)
    last, before = (float(np.sqrt(np.mean(error[-k * second:][:second] ** 2))) for k in (1, 2))
    return bool(np.isfinite(last) and last < BOUNDED_LATE and last <= GROWTH * before)


def bounded_long(preset: Preset, params: dict[str, object], period: float,
                 delay: int) -> bool:
    """Rule 4's check: the loop on ``preset`` with every command ``delay`` samples late, for
    LONG_LATE_DURATION on the +/-50 um sine: the last second's RMS error below BOUNDED_LATE and
    at most GROWTH x both the second's before and the SETTLED-th second's (a slow runaway)."""
    error = delayed_error(preset, params, SINE, LONG_LATE_DURATION, delay, period)
    second = round(1.0 / period)
    rms = np.sqrt(np.mean(error[:error.size // second * second].reshape(-1, second) ** 2,
                          axis=1))
    last = float(rms[-1])
    return bool(np.isfinite(last) and last < BOUNDED_LATE
                and last <= GROWTH * min(rms[-2], rms[SETTLED - 1]))
