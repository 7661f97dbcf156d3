"""Core tests of the offline closed loop (piezo_control.analysis.simulation) on the PX300 preset."""

from __future__ import annotations

import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.plant.load_schedule import load_at
from piezo_control.plant.presets import PAPER, PX300
from piezo_control.references.waveforms import Waveform

PI_GAINS = dict(mode="pi", kp=12501.0, ki=4.17e6, voltage_min=-7.5, voltage_max=7.5)


@pytest.mark.parametrize("frequency, amplitude, bound", [
    # measured when written: RMS error 3.7 % and 7.3 % of the amplitude
    (0.5, 50e-6, 0.10),
    (1.0, 50e-6, 0.15),
])
def test_pi_follows_a_slow_sine(frequency, amplitude, bound):
    run = simulate(Scenario(PX300, PI_GAINS, Waveform("sine", amplitude, 0.0, frequency), 2.0))
    n = 2000
    assert run.time.shape == (n,) and run.command.shape == (n,)
    assert run.time[1] - run.time[0] == pytest.approx(1e-3)
    for column in (run.reference, run.displacement, run.command):
        assert np.all(np.isfinite(column))
    assert np.all((run.command >= -7.5) & (run.command <= 7.5))
    error = run.reference - run.displacement
    assert np.sqrt(np.mean(error**2)) < bound * amplitude
    # it really moves: the displacement spans most of the +/-50 um
    assert np.ptp(run.displacement) > 1.6 * amplitude
    # controller_state columns agree with the run
    assert np.array_equal(run.state["command"], run.command)
    assert np.allclose(run.state["error"], error, atol=0, rtol=0)


def test_pi_saturates_on_an_unreachable_reference_and_stays_in_limits():
    # +/-200 um cannot be reached (+/-120 um of travel about mid-travel): output pins at the limits
    run = simulate(Scenario(PX300, PI_GAINS, Waveform("sine", 200e-6, 0.0, 1.0), 1.0))
    assert np.all(np.isfinite(run.command))
    assert run.command.max() == 7.5 and run.command.min() == -7.5
    assert np.all(np.abs(run.displacement) <= 5.0 / 41.67e3 + 1e-12)  # A/D range


def test_load_schedule():
    assert load_at([(0.5, 10.0)], 0.49) == 0.0
    assert load_at([(0.5, 10.0)], 0.5) == 10.0
    assert load_at([(0.2, 1.0), (0.4, -2.0)], 0.3) == 1.0
    assert load_at([(0.2, 1.0), (0.4, -2.0)], 1.0) == -2.0
    run = simulate(Scenario(PX300, PI_GAINS, Waveform("constant", 0.0, 0.0, 0.0), 0.4,
                            load_steps=[(0.1, 5.0)]))
    assert run.load_force[99] == 0.0 and run.load_force[100] == 5.0
    # 5 N on 8e4 N/m is 62.5 um open loop; it needs +39 V at the actuator (3.9 V of command,
    # inside the +/-7.5 V; 10 N would need 7.8 V and saturate). PI's integral removes it.
    assert np.min(run.displacement[100:]) < -20e-6
    assert abs(run.displacement[-1]) < 1e-6
    assert run.command[-1] == pytest.approx(5.0 / 0.128 / 10.0, rel=0.05)


def short_loops() -> list[Scenario]:
    """Closed loops that touch every branch of the kernel: adaptive with noise, a load step and
    saturation, PI on a square, the paper's plant open loop."""
    adaptive = dict(mode="adaptive", voltage_min=-7.5, voltage_max=7.5, regressor="desired",
                    ke_initial=10.431, theta0_initial=8.149, theta1_initial=651958.0,
                    theta2_initial=16.299, k1=300.0, k2=100.0, beta_0=1e4, beta_3=1e5,
                    sgn_width=1e-3, velocity_cutoff=100.0, dead_zone=1e-8, leakage=0.1)
    return [
        Scenario(PX300.with_sensor_noise(0.005), adaptive, Waveform("square", 60e-6, 0.0, 4.0),
                 0.3, load_steps=[(0.1, 4.0)], seed=5),
        Scenario(PX300, PI_GAINS, Waveform("triangle", 50e-6, 0.0, 5.0), 0.3),
        Scenario(replace(PAPER, model=PAPER.model.with_changes(damping_velocity=1e-3)), None,
                 Waveform("sine", 5.0, 0.0, 2.0), 0.2),
    ]


def save_runs(path: str) -> None:
    """Every signal of the short loops, into an .npz at ``path``."""
    signals = {}
    for i, scenario in enumerate(short_loops()):
        run = simulate(scenario)
        for name in ("reference", "displacement", "command", "load_force"):
            signals[f"{i}/{name}"] = getattr(run, name)
        signals.update({f"{i}/{name}": column for name, column in run.state.items()})
    np.savez(path, **signals)


def test_compiled_kernel_equals_its_python_source(tmp_path):
    """The compiled loop gives the numbers the Python source gives when run as Python
    (NUMBA_DISABLE_JIT=1), to the bit: no fastmath, the same libm."""
    pure, compiled = tmp_path / "pure.npz", tmp_path / "compiled.npz"
    code = (f"import sys; sys.path.insert(0, {str(Path(__file__).parent)!r});"
            f" import test_core_simulation as t; t.save_runs({str(pure)!r})")
    subprocess.run([sys.executable, "-c", code], check=True, timeout=600,
                   env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    save_runs(str(compiled))
    expected, got = np.load(pure), np.load(compiled)
    assert sorted(expected) == sorted(got) and len(got) > 30
    for name in expected:
        assert np.array_equal(got[name], expected[name], equal_nan=True), name
