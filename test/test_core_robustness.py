"""Issue 13: one configuration, never unstable, on every stage model with each quantity +/-20 %.

A constant 10 um reference held for 2 s (after 1 s to settle, the displacement stays within
5 um peak to peak) by the best controller (config/px300_demo.yaml) and by PI behind a notch
(config/px300_pi_notch.yaml), offline. The demo's PI is not among them: its gains are set for
px300 without a notch and oscillate on the Bouc-Wen stages (docs/control.md)."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.core.config_files import config_parameters
from piezo_control.core.simulation import Scenario, simulate
from piezo_control.core.waveforms import Waveform
from piezo_control.experiments.beyond import PI_NOTCH, SKIPPED, layer_parameters
from piezo_sim.presets import PERTURBATIONS, PRESETS, get_preset

STAGES = [(base, f"{quantity}{sign}20") for base in PRESETS if base not in SKIPPED
          for quantity in PERTURBATIONS for sign in "+-"]
HOLD = Waveform("constant", 0.0, 10e-6, 0.0)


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
