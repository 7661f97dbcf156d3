"""The vectorised batch mode: N loops at once on numpy equal N scalar runs of the same code."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from piezo_control.simulation import Scenario, simulate, simulate_batch
from piezo_control.waveforms import Waveform
from piezo_sim.presets import PX300

ADAPTIVE = dict(mode="adaptive", voltage_min=-7.5, voltage_max=7.5, regressor="desired",
                ke_initial=10.431, theta0_initial=8.149, theta1_initial=651958.0,
                theta2_initial=16.299, k1=300.0, k2=100.0, beta_0=1e4, beta_3=1e5,
                sgn_width=1e-3, velocity_cutoff=100.0)
PI = dict(mode="pi", kp=12501.0, ki=4.17e6, voltage_min=-7.5, voltage_max=7.5)


def varied(i: int, controller: dict, waveform: Waveform) -> Scenario:
    """Loop i: mass, K_E and Coulomb friction varied, a load step of its own."""
    p = PX300.lugre
    lugre = p.with_changes(mass=p.mass * (0.8 + 0.1 * (i % 5)),
                           force_per_volt=p.force_per_volt * (0.95 + 0.05 * (i % 3)),
                           coulomb_force=0.8 + 0.1 * (i % 4))
    return Scenario(replace(PX300, lugre=lugre), controller, waveform, 0.6,
                    load_steps=[(0.2 + 0.05 * i, 2.0 * (i % 3))])


@pytest.mark.parametrize("controller, waveform", [
    (ADAPTIVE, Waveform("sine", 50e-6, 0.0, 2.0)),
    (PI, Waveform("square", 25e-6, 25e-6, 2.0)),
], ids=["adaptive-sine", "pi-square"])
def test_batch_equals_scalar_runs(controller, waveform):
    scenarios = [varied(i, controller, waveform) for i in range(5)]
    batch = simulate_batch(scenarios)
    assert batch.displacement.shape == (600, 5)
    for i, scenario in enumerate(scenarios):
        run = simulate(scenario)
        assert np.array_equal(run.time, batch.time)
        for name in ("reference", "displacement", "command", "load_force"):
            assert np.allclose(getattr(batch, name)[:, i], getattr(run, name),
                               rtol=1e-12, atol=0.0), name
        for name, column in run.state.items():
            assert np.allclose(batch.state[name][:, i], column, rtol=1e-12, atol=1e-300), name
    # the loops really differ: the varied physics and loads give different commands
    assert np.ptp(batch.command[-1]) > 0.01


def test_batch_refuses_what_it_cannot_vary():
    base = varied(0, PI, Waveform("sine", 50e-6, 0.0, 1.0))
    with pytest.raises(ValueError, match="stiffness"):
        simulate_batch([base, replace(base, preset=replace(
            base.preset, lugre=base.preset.lugre.with_changes(stiffness=7e4)))])
    with pytest.raises(ValueError, match="differ only"):
        simulate_batch([base, replace(base, duration=0.5)])
