"""The batch mode: N loops, each the compiled scalar loop, equal N scalar runs to the bit."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate, simulate_batch
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PX300, Preset
from piezo_control.references.waveforms import Waveform

ADAPTIVE = {**config_parameters("px300_demo.yaml", "controller"), "mode": "adaptive"}
PI = dict(mode="pi", kp=12501.0, ki=4.17e6, voltage_min=-7.5, voltage_max=7.5)


def varied(i: int, controller: dict, waveform: Waveform, preset: Preset = PX300) -> Scenario:
    """Loop i: mass, K_E, Coulomb friction and stiffness varied, a load step and a seed of its
    own."""
    p = preset.model
    model = p.with_changes(mass=p.mass * (0.8 + 0.1 * (i % 5)),
                           force_per_volt=p.force_per_volt * (0.95 + 0.05 * (i % 3)),
                           coulomb_force=0.8 + 0.1 * (i % 4),
                           stiffness=p.stiffness * (0.9 + 0.1 * (i % 2)))
    return Scenario(replace(preset, model=model), controller, waveform, 0.6,
                    load_steps=[(0.2 + 0.05 * i, 2.0 * (i % 3))], seed=i)


@pytest.mark.parametrize("controller, waveform, preset", [
    (ADAPTIVE, Waveform("sine", 50e-6, 0.0, 2.0), PX300),
    (PI, Waveform("square", 25e-6, 25e-6, 2.0), PX300),
    (ADAPTIVE, Waveform("triangle", 40e-6, 0.0, 2.0), PX300.with_sensor_noise(0.005)),
], ids=["adaptive-sine", "pi-square", "adaptive-triangle-noise"])
def test_batch_equals_scalar_runs(controller, waveform, preset):
    scenarios = [varied(i, controller, waveform, preset) for i in range(5)]
    batch = simulate_batch(scenarios)
    assert batch.displacement.shape == (600, 5)
    for i, scenario in enumerate(scenarios):
        run = simulate(scenario)
        assert np.array_equal(run.time, batch.time)
        for name in ("reference", "displacement", "command", "load_force"):
            assert np.array_equal(getattr(batch, name)[:, i], getattr(run, name)), name
        for name, column in run.state.items():
            assert np.array_equal(batch.state[name][:, i], column), name
    # the loops really differ: the varied physics and loads give different commands
    assert np.ptp(batch.command[-1]) > 0.01


def test_batch_refuses_what_it_cannot_vary():
    base = varied(0, PI, Waveform("sine", 50e-6, 0.0, 1.0))
    with pytest.raises(ValueError, match="differ only"):
        simulate_batch([base, replace(base, preset=base.preset.with_sensor_noise(0.01))])
    with pytest.raises(ValueError, match="differ only"):
        simulate_batch([base, replace(base, duration=0.5)])
    with pytest.raises(ValueError, match="need a controller"):
        simulate_batch([replace(base, controller=None)])
