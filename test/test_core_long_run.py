"""Long run on the offline core: the px300 stage with sensor noise and a 10 N load switched on
and off every minute, tracked by the adaptive law with the demo gains (regressor: desired).

The suite runs 4 simulated minutes (40-80 s here); PIEZO_LONG_RUN_MINUTES=30 runs the full
30 minutes (about 5 min). The reference (-60 +/- 40 um, 1 Hz) is reachable with and without the
load inside the +/-7.5 V command range (10 N is 125 um of the stage's spring).
"""

from __future__ import annotations

import os

import numpy as np
import pytest
from ros_helpers import demo_params

from piezo_control.analysis.simulation import Run, Scenario, simulate
from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.params.spec import defaults
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

MINUTES = int(os.environ.get("PIEZO_LONG_RUN_MINUTES", "4"))
CONFIG = {**defaults(CONTROLLER_PARAMS), **demo_params()["controller"], "mode": "adaptive"}
WINDOW = 60_000  # samples: one minute, half with the load and half without
LOADS = [(30.0 + 60.0 * i, 10.0 if i % 2 == 0 else 0.0) for i in range(2 * MINUTES)]


@pytest.fixture(scope="module")
def run() -> Run:
    return simulate(Scenario(PX300.with_sensor_noise(0.005), CONFIG,  # 0.12 um of noise
                             Waveform("sine", 40e-6, -60e-6, 1.0), 60.0 * MINUTES,
                             load_steps=LOADS, seed=3))


def per_minute(run: Run, name: str) -> np.ndarray:
    return run.state[name][: MINUTES * WINDOW].reshape(MINUTES, WINDOW)


@pytest.mark.slow
def test_long_run_stays_finite_bounded_and_tracks(run: Run) -> None:
    error = per_minute(run, "error")
    rms = np.sqrt(np.mean(error**2, axis=1))
    print(f"\n{MINUTES} min: RMS error per minute {np.round(1e6 * rms, 3).tolist()} um;"
          f" theta0_hat at each minute's end {np.round(per_minute(run, 'theta0_hat')[:, -1], 2)}")
    assert np.all(np.isfinite(run.command)) and np.all(np.abs(run.command) <= 7.5)
    for i in range(4):
        values = run.state[f"theta{i}_hat"]
        limit = ControllerConfig.of(CONFIG).laws.adaptive.limit(i)
        assert np.all(np.isfinite(values)) and np.all(np.abs(values) <= limit)
    # The steady figure: the worst minute stays within 1.6 x the first (1.6 um measured, the
    # load steps' transients included); measured 1.5 x over 5 minutes.
    assert np.max(rms) < 1.6 * rms[0]


@pytest.mark.slow
def test_long_run_friction_estimate_does_not_drift(run: Run) -> None:
    # The demo's LuGre feedforward carries the friction (phi_0 = 0, eq. (17)): only the leakage
    # acts on theta0_hat, towards the value it starts at. Measured: every sample exactly
    # theta0_initial (8.149), so no margin: any drift at all fails.
    values = run.state["theta0_hat"]
    assert np.all(values == CONFIG["theta0_initial"])
    ends = per_minute(run, "theta0_hat")[:, -1]
    assert np.ptp(ends) == 0.0
