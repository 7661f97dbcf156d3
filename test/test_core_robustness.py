"""Offline robustness beyond the tracking tables (test_core_tracking_tables.py asserts those,
every layer on every stage of the tables on the four periodic references, learned).

The 48 perturbed stages (each stage model with each quantity +/-20 %): learned on the four
periodic references of the tables, the best controller (config/px300_demo.yaml) and PI behind
the notch (config/px300_pi_notch.yaml) as docs/control.md says beside the stage table. Under a
constant 10 um reference (nothing to learn: the learning is off) docs/control.md's limits say
which stages the demo's PI cannot hold, and that those two hold on all 48; and the best
controller rides out a burst of late commands."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.control.controller import Controller
from piezo_control.experiments.beyond import (
    PI_NOTCH,
    REFERENCES,
    SKIPPED,
    layer_parameters,
    table,
)
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PERTURBATIONS, PRESETS, get_preset
from piezo_control.plant.stage import Stage
from piezo_control.references.waveforms import Waveform

BASES = [base for base in PRESETS if base not in SKIPPED]
STAGES = [(base, "") for base in BASES] + [(base, f"{quantity}{sign}20") for base in BASES
                                           for quantity in PERTURBATIONS for sign in "+-"]
PERTURBED = [f"{base}:{p}" for base, p in STAGES if p]
BEST = "adaptive + feedforward + learning"
HOLD = Waveform("constant", 0.0, 10e-6, 0.0)
DT = 1e-3  # [s]
CHAIN = get_preset("px300").chain
AD_STEP = CHAIN.adc.lsb / CHAIN.sensor.gain  # [m] the 12-bit A/D's step: 58.6 nm
# docs/control.md, limits: under a constant 10 um reference the demo's PI is unstable on these
UNSTABLE_UNDER_PI = {f"{base} {p}".strip() for base in ("px300_bouc_wen", "px300_bouc_wen_creep")
                     for p in ("mass+20", "gain+20", "hysteresis-20", "stiffness-20")}
UNSTABLE_UNDER_PI |= {"px300_bouc_wen", "px300_pi gain+20"}


def held_ptp(layer: str) -> dict[str, float]:
    """Peak-to-peak displacement [m] over 1-2 s of a 10 um hold, by stage."""
    controller = {**config_parameters("px300_demo.yaml", "controller"),
                  **layer_parameters(layer)}
    return {f"{base} {perturbation}".strip():
            float(np.ptp(simulate(Scenario(get_preset(base, perturbation), controller, HOLD,
                                           2.0)).displacement[1000:]))
            for base, perturbation in STAGES}


def learned(layer: str) -> tuple[list[float], dict[str, list[float]]]:
    """RMS errors [nm] on each reference of the tables, learned as there (12 s, the error over
    the 13th second; piezo_control.experiments.beyond): px300's, and each perturbed stage's."""
    columns = [f"{reference} [nm]" for reference in REFERENCES]
    rows = {row["stage"]: [row[column] for column in columns]
            for row in table(["px300", *PERTURBED], [layer])}
    px300 = rows.pop("px300")
    assert len(rows) == 48
    return px300, rows


def worst_ratios(px300: list[float], rows: dict[str, list[float]]) -> dict[str, float]:
    """Each stage's largest figure over px300's of the same reference."""
    return {stage: max(nm / p for nm, p in zip(figures, px300)) for stage, figures in rows.items()}


def test_learned_the_best_controller_tracks_every_perturbed_stage_as_the_docs_say():
    """None unstable (at most 0.4 um RMS; the +/-50 um sine at 0 V is 35 um), within 2x of
    px300 on 32 of the 48, at worst 16x: px300_bouc_wen with stiffness -20 % on the +/-50 um
    sine (380 nm), where the table's stages are all within 2x."""
    px300, rows = learned(BEST)
    worst = worst_ratios(px300, rows)
    over = {stage for stage, ratio in worst.items() if ratio > 2.0}
    assert len(over) == 16 and all(stage.startswith(("px300_bouc_wen", "px300_pi"))
                                   for stage in over)
    assert max(worst, key=worst.get) == "px300_bouc_wen stiffness-20"
    assert round(max(worst.values())) == 16
    assert max(max(figures) for figures in rows.values()) < 400.0


def test_learned_pi_behind_the_notch_is_within_1_35x_on_every_perturbed_stage():
    """As within 1.25x on the table's stages (measured at most 1.3499x, px300_pi_creep with
    gain -20 %)."""
    assert max(worst_ratios(*learned(PI_NOTCH)).values()) < 1.35


@pytest.mark.parametrize("layer", [BEST, PI_NOTCH])
def test_a_constant_reference_is_held_on_every_perturbed_stage(layer):
    """Held: within 3 A/D steps peak to peak (measured at most 3 steps, on the stiffness -20 %
    stages; the +/-2.4 um limit cycle of an unstable loop is 80)."""
    ptp = held_ptp(layer)
    assert len(ptp) == 6 + 48
    assert {stage: p for stage, p in ptp.items() if p > 3 * AD_STEP + 1e-12} == {}


def test_the_demos_pi_is_unstable_on_the_stages_the_docs_name():
    """Unstable: over 5 um peak to peak (9.6-240 um measured; every other stage within 1.5)."""
    ptp = held_ptp("pi")
    assert {stage for stage, p in ptp.items() if p > 5e-6} == UNSTABLE_UNDER_PI


def delayed_loop(controller: dict, seconds: float, late: range) -> tuple[np.ndarray, np.ndarray]:
    """(error [m], command [V]) of px300 on the demo's +/-50 um sine, the commands of the
    samples in ``late`` applied a sample late (held from t_k+1, not t_k), as the nodes apply
    them when a loaded machine delays the controller."""
    law = Controller(controller)
    sine = Waveform("sine", 50e-6, 0.0, 1.0)
    law.follow_reference(sine)
    stage = Stage(get_preset("px300"))
    reading, previous = stage.measure(), 0.0
    samples = round(seconds / DT)
    error, command = np.empty(samples), np.empty(samples)
    for k in range(samples):
        reference = sine.evaluate(k * DT)
        command[k] = law.step(tuple(reference), reading, DT)
        error[k] = reference.position - reading
        reading = stage.step_and_measure(previous if k in late else command[k], DT)
        previous = command[k]
    return error, command


def test_the_best_controller_rides_out_a_burst_of_late_commands():
    """0.4 s of commands a sample late: config/px300_demo.yaml stays off the limits and comes
    back; with k2 200 and the hysteresis feedforward it ran away at the limits (97 um RMS). A
    sample of delay for good is beyond it (docs/control.md)."""
    demo = config_parameters("px300_demo.yaml", "controller")
    error, command = delayed_loop(demo, 5.0, range(1500, 1900))
    assert np.abs(command).max() < demo["voltage_max"]
    rms = [np.sqrt(np.mean(error[k:k + 500] ** 2)) for k in (1500, 2500, 4500)]
    # measured 0.33 um over the burst's 0.5 s (9.7 um with the hysteresis feedforward)
    assert rms[0] < 1e-6
    # the learning replays what it saw, less each period: 0.15 um a period after, 0.06 3 later
    assert rms[2] < 0.6 * rms[1] and rms[2] < 0.2e-6
    _, faster = delayed_loop({**demo, "k2": 200.0, "feedforward": "hysteresis"}, 2.5,
                             range(1500, 1900))
    assert np.abs(faster).max() == demo["voltage_max"]  # the yardstick runs away
