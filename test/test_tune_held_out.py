"""The tune on stages no design choice looked at (HELD_OUT_SEEDS of plant/random_stages; the
rules of piezo_control.tuning were chosen on DESIGN_SEEDS, px300 and its Bouc-Wen and
Prandtl-Ishlinskii models): each drawn, its identification record made offline, tuned from that
record alone, then run on the true stage, offline (deterministic)."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.plant.presets import perturbed
from piezo_control.plant.random_stages import HELD_OUT_SEEDS, draw_stage
from piezo_control.references.waveforms import Waveform
from piezo_control.tuning.blas import one_blas_thread
from piezo_control.tuning.design import controller_parameters, design
from piezo_control.tuning.late_check import (
    BOUNDED_LATE,
    GROWTH,
    LONG_LATE_DURATION,
    SETTLED,
    bounded_late,
    bounded_long,
    late_presets,
)
from piezo_control.tuning.learning_design import design_learning
from piezo_control.tuning.loop import DELAYS
from piezo_control.tuning.model import identify_stage, offline_record
from piezo_control.tuning.prediction import STANDARD, delayed_error, targets, tracking

# The worst held-out stage's error over its target, per reference, as the design reaches it
# (docs/tuning.md gives the figures): the targets where met, the reached ratio where not (the
# +/-50 um sine with noise, the 25 Hz triangle: the learning convergent 0-3 samples late costs
# Q's cutoff).
REACHED = dict(zip(STANDARD, (2.7, 1.05, 1.0, 1.0, 2.5)))
SINE = Waveform("sine", 50e-6, 0.0, 1.0)
PERTURBED_REACHED = 1e-6  # [m] RMS on the +/-50 um sine, the worst perturbed held-out stage


@pytest.fixture(scope="module")
def tuned():
    """(true stage, design, its errors on STANDARD) per held-out seed."""
    result = {}
    for seed in HELD_OUT_SEEDS:
        stage = draw_stage(seed)
        with one_blas_thread():
            found = design(identify_stage(offline_record(stage, seed=seed)))
        result[seed] = (stage, found, tracking(stage, found.parameters))
    return result


def test_the_worst_held_out_stage_tracks_as_the_design_reaches(tuned):
    worst = {name: 0.0 for name in STANDARD}
    for stage, found, errors in tuned.values():
        goal = targets(stage.chain.sensor.noise_std / stage.chain.sensor.gain)
        for name, error in errors.items():
            worst[name] = max(worst[name], error / goal[name])
    assert all(worst[name] <= REACHED[name] for name in STANDARD), worst


def test_each_tuned_loop_holds_its_stage_perturbed_and_three_samples_late(tuned):
    """Mass, stiffness and gain each +/-20 % of the true stage: the tuned loop still tracks
    the +/-50 um sine (within PERTURBED_REACHED after 12 s of learning); every command three
    samples late for LONG_LATE_DURATION, 16 s: every one stays bounded (late_check.bounded_long's
    measure: the last second's RMS below BOUNDED_LATE, 30 um, and at most GROWTH, 1.2, times
    the second's before and the SETTLED-th second's, so that a slow runaway shows)."""
    perturbed_errors, late = {}, {}
    for seed, (stage, found, _) in tuned.items():
        # the offline record applies each command at its own sample: the tune says so
        assert found.stage.delay == 0 and found.margins[0].stable and found.robust, seed
        for quantity in ("mass", "stiffness", "gain"):
            for percent in (-20.0, 20.0):
                moved = perturbed(stage, quantity, percent)
                error = tracking(moved, found.parameters, (next(iter(STANDARD)),))
                perturbed_errors[seed, quantity, percent] = max(error.values())
        error = delayed_error(stage, found.parameters, SINE, LONG_LATE_DURATION, 3)
        late[seed] = [float(np.sqrt(np.mean(error[k:k + 1000] ** 2)))
                      for k in ((SETTLED - 1) * 1000, error.size - 2000, error.size - 1000)]
    assert max(perturbed_errors.values()) < PERTURBED_REACHED, perturbed_errors
    bounded = {seed for seed, (settled, before, last) in late.items()
               if last < BOUNDED_LATE and last <= GROWTH * before and last <= GROWTH * settled}
    assert bounded == set(HELD_OUT_SEEDS), {seed: [round(e * 1e6, 2) for e in errors]
                                           for seed, errors in late.items()}


def test_the_learning_convergent_on_time_alone_is_refused_where_it_runs_away_late(tuned):
    """Rule 4 on held-out 1000: the learning convergent at the record's delay alone (a higher
    Q) holds the true stage 3 samples late through 4 s and runs away after (measured 21 um RMS
    in its 7th second, 109 um in its 8th); the 16 s runs of late_check.bounded_long refuse it on
    some corner of the identified model that the 4 s check passes, so the design keeps rule
    2's learning."""
    stage, found, _ = tuned[1000]
    identified = found.stage
    higher = design_learning(identified, found.law, found.learning.gain, (identified.delay,))
    assert higher.cutoff > found.learning.cutoff
    params, _ = controller_parameters(identified, found.law, higher)
    error = delayed_error(stage, params, SINE, LONG_LATE_DURATION, 3)
    rms = np.sqrt(np.mean(error.reshape(-1, 1000) ** 2, axis=1))
    assert rms[SETTLED - 1] < BOUNDED_LATE and rms[SETTLED - 1] <= GROWTH * rms[SETTLED - 2]
    assert rms[-1] > BOUNDED_LATE, rms
    assert any(bounded_late(preset, params, identified.period)
               and not bounded_long(preset, params, identified.period, DELAYS[-1])
               for preset in late_presets(identified))
    assert found.learning.delays == DELAYS
