"""Tracking on the standard references, offline: what a parameter file gives on a stage (the
identified model for the design's prediction, a true stage for a check).

The references and the measure are experiments/beyond.py's (RMS of reference - measured
displacement over the last second after 12 s of learning) and a faster triangle, 25 Hz, whose
error is taken on the central 80 % of each line (its corners left out). The targets are
docs/tuning.md's; the sine's tightens with sensor noise sigma to 1.5 sqrt(sigma^2 + q^2), q the
A/D's RMS step.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

import numpy as np

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.experiments.beyond import DURATION, REFERENCES, TARGETS
from piezo_control.plant.presets import Preset
from piezo_control.references.waveforms import Waveform

FAST_TRIANGLE = "triangle +/-50 um 25 Hz"
STANDARD = {**REFERENCES, FAST_TRIANGLE: Waveform("triangle", 50e-6, 0.0, 25.0, 0.004)}
LINE_SHARE = 0.8  # of each line of the fast triangle, about its middle, is measured
BASE_TARGETS = dict(zip(STANDARD, (*TARGETS, 300e-9)))  # [m]
NOISE_FACTOR = 1.5  # the sine's target with noise: this times the noise and A/D floor
QUANTISATION = 16.9e-9  # [m] RMS of the 12-bit A/D's 58.6 nm step (lsb / sqrt(12))


def targets(noise: float) -> dict[str, float]:
    """[m] per reference of STANDARD for a sensor noise of ``noise`` [m]: the +/-50 um sine's
    is the lower of 50 nm and NOISE_FACTOR sqrt(noise^2 + QUANTISATION^2).

    Parameters
    ----------
    noise : float
        The sensor noise's standard deviation [m].

    Returns
    -------
    dict of str to float
    """
    floor = NOISE_FACTOR * math.hypot(noise, QUANTISATION)
    first = next(iter(STANDARD))
    return {**BASE_TARGETS, first: min(BASE_TARGETS[first], floor)}


def measured_error(name: str, time: np.ndarray, error: np.ndarray,
                   duration: float = DURATION) -> float:
    """RMS [m] of ``error`` over the last second, on the fast triangle the central LINE_SHARE
    of each line only."""
    tail = time > duration - 1.0 - 1e-9
    if name == FAST_TRIANGLE:
        half = 0.5 / STANDARD[name].frequency
        phase = (time % half) / half
        tail &= np.abs(phase - 0.5) <= 0.5 * LINE_SHARE
    return float(np.sqrt(np.mean(error[tail] ** 2)))


def tracking(preset: Preset, controller: Mapping[str, object],
             references: tuple[str, ...] = tuple(STANDARD), duration: float = DURATION,
             seed: int = 0) -> dict[str, float]:
    """The RMS error [m] on each reference, offline, from rest.

    Parameters
    ----------
    preset : Preset
        The stage.
    controller : mapping
        The controller's parameters.
    references : tuple of str, optional
        Keys of STANDARD; all by default.
    duration : float, optional
        [s]; DURATION by default.
    seed : int, optional
        Of the sensor noise.

    Returns
    -------
    dict of str to float
    """
    result = {}
    for name in references:
        run = simulate(Scenario(preset, dict(controller), STANDARD[name], duration, seed=seed))
        error = run.reference - run.displacement
        result[name] = measured_error(name, run.time, error, duration)
    return result


def tracking_batch(presets: list[Preset], controller: Mapping[str, object],
                   references: tuple[str, ...] = tuple(STANDARD),
                   duration: float = DURATION) -> list[dict[str, float]]:
    """:func:`tracking` on several stages at once (simulate_batch: they may differ only in
    their model), one dict a stage."""
    from piezo_control.analysis.simulation import simulate_batch

    result: list[dict[str, float]] = [{} for _ in presets]
    for name in references:
        runs = simulate_batch([Scenario(preset, dict(controller), STANDARD[name], duration)
                               for preset in presets])
        error = runs.reference - runs.displacement
        for i in range(len(presets)):
            result[i][name] = measured_error(name, runs.time, error[:, i], duration)
    return result


def worst_ratio(errors: Mapping[str, float], goal: Mapping[str, float]) -> float:
    """The largest error over its target (NaN errors count as infinite)."""
    return max((errors[n] / goal[n] if math.isfinite(errors[n]) else math.inf) for n in errors)


def delayed_error(preset: Preset, controller: Mapping[str, object], waveform: Waveform,
                  duration: float, delay: int, period: float = 1e-3) -> np.ndarray:
    """Reference - measured displacement [m] at each sample of a run whose every command is
    applied ``delay`` samples late (held from t_k+delay; before the first, 0 V), a driver's
    delay; controller and stage step by step as the offline core runs them.

    Parameters
    ----------
    preset : Preset
        The stage.
    controller : mapping
        The controller's parameters.
    waveform : Waveform
        The reference.
    duration : float
        [s].
    delay : int
        [samples], >= 0.
    period : float, optional
        T [s]; 1 ms by default.

    Returns
    -------
    numpy.ndarray
        The error at each sample [m].
    """
    from piezo_control.control.controller import Controller
    from piezo_control.plant.stage import Stage

    law = Controller(dict(controller))
    law.follow_reference(waveform)
    stage = Stage(preset)
    reading = stage.measure()
    pending = [0.0] * delay
    samples = round(duration / period)
    error = np.empty(samples)
    for k, reference in enumerate(waveform.samples(0, samples, period)):
        pending.append(law.step(tuple(reference), reading, period))
        error[k] = reference[0] - reading
        reading = stage.step_and_measure(pending.pop(0), period)
    return error
