"""Long run on the offline core, the 30 minutes docs/safety.md quotes: the px300 stage with
sensor noise and a 10 N load switched on and off every minute, tracked by the adaptive law with
the demo's controller (regressor: desired; the LuGre feedforward and the learning on).

The reference (-60 +/- 40 um, 1 Hz) is reachable with and without the load inside the +/-7.5 V
command range (10 N is 125 um of the stage's spring; without the learning the command never
saturates). One module-scoped run (1.8 million samples, about 10 s) serves every test.
"""

from __future__ import annotations

import numpy as np
import pytest
from ros_helpers import demo_params

from piezo_control.analysis.simulation import Run, Scenario, simulate
from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.params.spec import defaults
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

MINUTES = 30
CONFIG = {**defaults(CONTROLLER_PARAMS), **demo_params()["controller"], "mode": "adaptive"}
WINDOW = 60_000  # samples: one minute, half with the load and half without
LOAD = 10.0  # [N]
LOADS = [(30.0 + 60.0 * i, LOAD if i % 2 == 0 else 0.0) for i in range(2 * MINUTES)]
LOAD_ESTIMATE = LOAD / PX300.model.mass  # [m/s^2] theta3 = F_L / m (eq. 10): 81.5
FIXED = ("ke_hat", "theta0_hat", "theta1_hat", "theta2_hat")
INITIAL = {"ke_hat": "ke_initial", "theta0_hat": "theta0_initial",
           "theta1_hat": "theta1_initial", "theta2_hat": "theta2_initial"}


@pytest.fixture(scope="module")
def run() -> Run:
    return simulate(Scenario(PX300.with_sensor_noise(0.005), CONFIG,  # 0.12 um of noise
                             Waveform("sine", 40e-6, -60e-6, 1.0), 60.0 * MINUTES,
                             load_steps=LOADS, seed=3))


def per_minute(run: Run, name: str) -> np.ndarray:
    return run.state[name][: MINUTES * WINDOW].reshape(MINUTES, WINDOW)


HALVES = np.arange(2 * MINUTES)
LOADED = HALVES % 4 % 3 != 0  # half-minutes 1, 2, 5, 6, ...: the load on from 30 s to 90 s, ...


def half_minute_ends(run: Run, name: str) -> tuple[np.ndarray, np.ndarray]:
    """``name`` at the end of each half-minute with the load, and of each without."""
    ends = run.state[name][WINDOW // 2 - 1:: WINDOW // 2][: 2 * MINUTES]
    return ends[LOADED], ends[~LOADED]


@pytest.mark.slow
def test_long_run_stays_finite_bounded_and_tracks(run: Run) -> None:
    error = per_minute(run, "error")
    rms = np.sqrt(np.mean(error**2, axis=1))
    print(f"\n{MINUTES} min: RMS error per minute {np.round(1e6 * rms, 3).tolist()} um")
    assert np.all(np.isfinite(run.command)) and np.all(np.abs(run.command) <= 7.5)
    for i in range(4):
        values = run.state[f"theta{i}_hat"]
        limit = ControllerConfig.of(CONFIG).laws.adaptive.limit(i)
        assert np.all(np.isfinite(values)) and np.all(np.abs(values) <= limit)
    # No growth: minutes alike (the load on over their second half, or their first) within 3 %
    # of the first of their kind; measured 3.66-3.69 and 4.05-4.07 um over the 30 minutes, the
    # load steps' transients included.
    for alike in (rms[0::2], rms[1::2]):
        assert np.all(np.abs(alike / alike[0] - 1.0) < 0.03)
    assert np.all(rms < 4.5e-6)  # tracking: the -60 +/- 40 um sine, at 0 V, is 66 um RMS


@pytest.mark.slow
def test_long_run_estimates_do_not_drift(run: Run) -> None:
    """The demo's LuGre feedforward carries the friction (phi_0 = 0, eq. (17)) and the demo
    adapts neither KE, theta1 nor theta2: those stay at their initial values, every sample
    exactly (measured; no margin: any drift at all fails). theta3_hat, the load estimate, follows
    the load: F_L / m with it, 0 without, leakage (0.2 1/s) pulling it back."""
    for name in FIXED:
        assert np.all(run.state[name] == CONFIG[INITIAL[name]]), name
    loaded, unloaded = half_minute_ends(run, "theta3_hat")
    print(f"\ntheta3_hat at the end of each loaded half-minute {np.round(loaded, 2).tolist()},"
          f" of each unloaded {np.round(unloaded, 2).tolist()} m/s^2")
    # measured 78.6-79.1 (3 % under F_L / m) and -1.1 to -0.6
    assert np.all(np.abs(loaded / LOAD_ESTIMATE - 1.0) < 0.05)
    assert np.all(np.abs(unloaded) < 0.02 * LOAD_ESTIMATE)
    # no drift over the 30 minutes: like half-minutes within 1 % of F_L / m (measured 0.7 %)
    assert np.ptp(loaded) < 0.01 * LOAD_ESTIMATE and np.ptp(unloaded) < 0.01 * LOAD_ESTIMATE


@pytest.mark.slow
def test_long_run_tracks_under_the_load(run: Run) -> None:
    """A period at the output's limits scales the learning's memory down (eq. (L3)'s
    SATURATED_FORGETTING): the correction learned without the load, which under it drove the
    command to +7.5 V each period and so was never updated again (9.3 um RMS for the whole
    load), unwinds in a few periods and the learning goes on under the load."""
    error = run.state["error"][: MINUTES * WINDOW].reshape(2 * MINUTES, WINDOW // 2)
    settled = np.sqrt(np.mean(error[:, 5000:] ** 2, axis=1))  # 5 s after each step
    print(f"\nRMS error 5 s after each load step, loaded {np.round(1e6 * settled[LOADED], 3)}"
          f" um, unloaded {np.round(1e6 * settled[~LOADED], 3)} um")
    # measured 0.27-0.42 um with the load and without (0.71 um with the load, learning off)
    assert np.all(settled < 0.5e-6)
