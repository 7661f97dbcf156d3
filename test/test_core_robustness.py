"""One configuration for every stage: never unstable on any stage model, each quantity +/-20 %.

A constant 10 um reference held for 2 s (after 1 s to settle, the displacement stays within
5 um peak to peak) by the best controller (config/px300_demo.yaml) and by PI behind a notch
(config/px300_pi_notch.yaml), offline. The demo's PI is not among them: its gains are set for
px300 without a notch and oscillate on the Bouc-Wen stages (docs/control.md)."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.control.controller import Controller
from piezo_control.experiments.beyond import PI_NOTCH, SKIPPED, layer_parameters
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PERTURBATIONS, PRESETS, get_preset
from piezo_control.plant.stage import Stage
from piezo_control.references.waveforms import Waveform

STAGES = [(base, f"{quantity}{sign}20") for base in PRESETS if base not in SKIPPED
          for quantity in PERTURBATIONS for sign in "+-"]
HOLD = Waveform("constant", 0.0, 10e-6, 0.0)
DT = 1e-3  # [s]


@pytest.mark.parametrize("layer", ["adaptive + feedforward + learning", PI_NOTCH, "pi"])
def test_a_constant_reference_is_held_on_every_perturbed_stage(layer):
    controller = {**config_parameters("px300_demo.yaml", "controller"),
                  **layer_parameters(layer)}
    oscillating = []
    for base, perturbation in STAGES:
        run = simulate(Scenario(get_preset(base, perturbation), controller, HOLD, 2.0))
        if np.ptp(run.displacement[1000:]) > 5e-6:
            oscillating.append(f"{base} {perturbation}")
    if layer == "pi":  # the yardstick: the stages PI's gains cannot hold without the notch
        assert any(name.startswith("px300_bouc_wen") for name in oscillating)
    else:
        assert oscillating == []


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
