"""Core tests of the plant model: eq. (1)-(5) by hand, the integrator against a Radau reference,
and stiffness (finite state, bristle bound) at 1 ms periods.

The Radau reference uses piezo_control.plant.models.lugre.derivatives as its right-hand side (that
function is itself checked against the printed equations by hand below); the integrator under test
(Stage / advance / extrapolated_step / implicit_step) is different code.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from piezo_control.plant.models.lugre import (
    LuGreParams,
    derivatives,
    friction_force,
    implicit_step,
    stribeck_h,
)
from piezo_control.plant.presets import PAPER, PX300, get_preset
from piezo_control.plant.stage import Stage, advance

PERIOD = 1e-3


# --------------------------------------------------------------------------------------------
# eq. (1)-(5) by hand
# --------------------------------------------------------------------------------------------


def test_paper_preset_values_are_the_printed_ones():
    p = PAPER.model
    assert (p.sigma0, p.sigma1, p.sigma2) == (1e5, math.sqrt(1e5), 0.4)
    assert (p.coulomb_force, p.stiction_force, p.stribeck_velocity) == (1.0, 1.5, 1e-3)
    assert (p.mass, p.force_per_volt, p.stiffness, p.damping_velocity) == (1.0, 1.0, 0.0, None)
    assert get_preset("paper") is PAPER and get_preset("px300") is PX300
    with pytest.raises(ValueError, match="nope"):
        get_preset("nope")


@pytest.mark.parametrize("v", [0.0, 1e-4, -1e-4, 1e-3, -1e-3, 2.5e-3, 0.05, -3.0])
def test_stribeck_h_is_eq3(v):
    # eq. (3): sigma0 h(v) = fc + (fs - fc) exp(-(v/vs)^2), PAPER values
    expected = (1.0 + (1.5 - 1.0) * math.exp(-((v / 1e-3) ** 2))) / 1e5
    assert stribeck_h(PAPER.model.constants, v) == pytest.approx(expected, rel=1e-14)


def test_stribeck_h_limits():
    p = PAPER.model
    assert stribeck_h(p.constants, 0.0) == pytest.approx(1.5e-5, rel=1e-15)  # fs / sigma0
    assert stribeck_h(p.constants, 1.0) == pytest.approx(1.0e-5, rel=1e-15)  # fc / sigma0
    # v = vs: exp(-1)
    assert stribeck_h(p.constants, 1e-3) == pytest.approx((1.0 + 0.5 / math.e) / 1e5, rel=1e-14)


# (x, v, z, u, F_L) states for the hand check
STATES = [
    (0.0, 0.0, 0.0, 0.0, 0.0),
    (1e-5, 0.0, 5e-6, 2.0, 0.0),
    (2e-4, 1e-3, 8e-6, 5.0, 0.3),
    (-3e-4, -2e-3, -1.2e-5, -4.0, -0.1),
    (0.1, 0.05, 1.0e-5, 100.0, 10.0),
    (1.2e-4, -4e-4, 3e-6, 75.0, 0.0),
]


@pytest.mark.parametrize("preset", [PAPER, PX300], ids=["paper", "px300"])
@pytest.mark.parametrize("state", STATES)
def test_derivatives_are_eq4_eq5_by_hand(preset, state):
    p = preset.model
    x, v, z, u, load = state
    h = (
        p.coulomb_force
        + (p.stiction_force - p.coulomb_force) * math.exp(-((v / p.stribeck_velocity) ** 2))
    ) / p.sigma0  # (3)
    zdot = v - abs(v) * z / h  # (1)
    f_h = p.sigma0 * z - p.sigma1 * z * abs(v) / h + (p.sigma1 + p.sigma2) * v  # (4)
    accel = (p.force_per_volt * u - f_h - p.stiffness * x - load) / p.mass  # (5) + spring
    dx, dv, dz = derivatives(p.constants, x, v, z, u, load)
    assert dx == v
    scale_a = (
        abs(p.force_per_volt * u)
        + abs(p.sigma0 * z)
        + abs(p.sigma1 * v)
        + abs(p.stiffness * x)
        + abs(load)
        + 1e-12
    ) / p.mass
    assert dv == pytest.approx(accel, abs=1e-13 * scale_a)
    assert dz == pytest.approx(zdot, abs=1e-15 * (abs(v) + 1e-12))
    # (2) and (4) are the same force
    f2 = p.sigma0 * z + p.sigma1 * zdot + p.sigma2 * v
    assert friction_force(p.constants, v, z) == pytest.approx(f2, abs=1e-13 * (scale_a * p.mass))


def test_velocity_dependent_damping_option():
    p = PAPER.model.with_changes(damping_velocity=1e-3)
    x, v, z, u = 0.0, 2e-3, 4e-6, 3.0
    h = (1.0 + 0.5 * math.exp(-4.0)) / 1e5
    zdot = v - abs(v) * z / h
    s1 = math.sqrt(1e5) * math.exp(-4.0)  # sigma1 exp(-(v/vd)^2)
    f_h = 1e5 * z + s1 * zdot + 0.4 * v
    _, dv, _ = derivatives(p.constants, x, v, z, u, 0.0)
    assert dv == pytest.approx(u - f_h, rel=1e-12)


def test_lugre_params_refuse_nonphysical_values():
    with pytest.raises(ValueError, match="mass"):
        PAPER.model.with_changes(mass=0.0)
    with pytest.raises(ValueError, match="stiffness"):
        PAPER.model.with_changes(stiffness=-1.0)
    with pytest.raises(ValueError, match="damping_velocity"):
        PAPER.model.with_changes(damping_velocity=0.0)


@pytest.mark.parametrize("preset", [PAPER, PX300], ids=["paper", "px300"])
@pytest.mark.parametrize("dt", [1e-3, 2.5e-4, 1e-5])
def test_implicit_step_solves_the_frozen_backward_euler_system(preset, dt):
    """Residuals of x1 = x0 + dt v1, z1 = z0 + dt (v1 - a z1),
    m (v1 - v0)/dt = K_E u - F_L - k x1 - [sigma0 z1 + sigma1 (v1 - a z1) + sigma2 v1],
    a = |v0|/h(v0), i.e. eq. (1), (2), (5) with |v|/h frozen at the step's start."""
    p = preset.model
    for x0, v0, z0, u, load in STATES:
        x1, v1, z1 = implicit_step(p.constants, x0, v0, z0, u, load, dt)
        a = abs(v0) / stribeck_h(p.constants, v0)
        assert x1 == pytest.approx(x0 + dt * v1, abs=1e-15 * (abs(x0) + abs(dt * v1)) + 1e-300)
        assert z1 - z0 == pytest.approx(
            dt * (v1 - a * z1), abs=1e-12 * (abs(z0) + abs(dt * v1)) + 1e-300
        )
        force = (
            p.force_per_volt * u
            - load
            - p.stiffness * x1
            - (p.sigma0 * z1 + p.sigma1 * (v1 - a * z1) + p.sigma2 * v1)
        )
        scale = (
            abs(p.force_per_volt * u)
            + abs(load)
            + abs(p.stiffness * x1)
            + p.sigma0 * abs(z1)
            + p.sigma1 * abs(v1)
            + p.mass * abs(v0) / dt
            + 1e-9
        )
        assert p.mass * (v1 - v0) / dt == pytest.approx(force, abs=1e-11 * scale)


# --------------------------------------------------------------------------------------------
# Stage vs a tight Radau reference
# --------------------------------------------------------------------------------------------


def radau_reference(params: LuGreParams, y0, volts_per_period, period=PERIOD):
    """Absolute x after every period, each period integrated with its held voltage."""
    y = np.asarray(y0[:3], dtype=float)
    out = np.empty(len(volts_per_period))
    for k, u in enumerate(volts_per_period):
        sol = solve_ivp(
            lambda t, s, u=u: derivatives(
                params.constants, float(s[0]), float(s[1]), float(s[2]), u, 0.0),
            (k * period, (k + 1) * period),
            y,
            method="Radau",
            rtol=1e-10,
            atol=1e-13,
        )
        assert sol.success, sol.message
        y = sol.y[:, -1]
        out[k] = y[0]
    return out


def stage_run(preset, volts_per_period, rest_command):
    stage = Stage(preset)
    stage.reset(rest_command)
    y0 = stage.state
    out = np.empty(len(volts_per_period))
    for k, u in enumerate(volts_per_period):
        stage.step(u, PERIOD)
        out[k] = stage.state[0]
    return y0, out


def test_stage_matches_radau_on_fig2_scenario():
    """Fig. 2: PAPER, u = 5 sin(2 pi t) V held per 1 ms period, 2 s from rest.
    Measured: max error 0.0143 % of peak |x| (peak 0.519 m of drift); docs/control.md: 0.02 %."""
    volts = [5.0 * math.sin(2.0 * math.pi * k * PERIOD) for k in range(2000)]
    y0, x_stage = stage_run(PAPER, volts, 0.0)
    assert y0[:3] == (0.0, 0.0, 0.0)
    x_ref = radau_reference(PAPER.model, y0, volts)
    peak = np.max(np.abs(x_ref))
    assert 0.3 < peak < 0.7  # the free mass slides ~0.5 m: the printed model has no spring
    assert np.max(np.abs(x_stage - x_ref)) <= 2e-4 * peak


def test_stage_matches_radau_on_px300_without_chain():
    """PX300 physics, chain off: u = 75 + 75 sin(2 pi t) actuator volts, from reset(75).
    One full 1 Hz cycle (1 s: the error is evenly spread, its maximum is at t = 0.12 s; 2 s would
    cost 35 s of Radau). Measured: max error 0.065 % of peak |x| (227 um); docs/control.md:
    0.1 %."""
    preset = PX300.without_chain()
    p = preset.model
    volts = [75.0 + 75.0 * math.sin(2.0 * math.pi * k * PERIOD) for k in range(1000)]
    y0, x_stage = stage_run(preset, volts, 75.0)
    # reset(75): static equilibrium x = K_E u / k = 120 um (mid-travel), at rest, bristles relaxed
    assert y0[0] == pytest.approx(p.force_per_volt * 75.0 / p.stiffness, rel=1e-15)
    assert y0[0] == pytest.approx(120e-6, rel=1e-12)
    assert y0[1:3] == (0.0, 0.0)
    x_ref = radau_reference(p, y0, volts)
    peak = np.max(np.abs(x_ref))
    assert 200e-6 < peak < 250e-6
    assert np.max(np.abs(x_stage - x_ref)) <= 1e-3 * peak


# --------------------------------------------------------------------------------------------
# Stiffness: large fast inputs at 1 ms periods
# --------------------------------------------------------------------------------------------


def _check_bounded_run(preset, commands):
    p = preset.model
    z_max = p.stiction_force / p.sigma0  # max over v of h(v): h(0) = fs / sigma0
    stage = Stage(preset)
    stage.reset(0.0)
    worst_v = 0.0
    for u in commands:
        stage.step(u, PERIOD)
        x, v, z = stage.state[:3]
        assert math.isfinite(x) and math.isfinite(v) and math.isfinite(z)
        assert abs(z) <= z_max * (1.0 + 1e-12), (u, stage.state)
        worst_v = max(worst_v, abs(v))
    return worst_v


@pytest.mark.parametrize("frequency", [0.5, 10.0, 100.0, 500.0])
def test_paper_square_100V_stays_finite_and_bristle_bounded(frequency):
    commands = [
        100.0 if math.sin(2.0 * math.pi * frequency * k * PERIOD + 1e-9) >= 0.0 else -100.0
        for k in range(2000)
    ]
    worst_v = _check_bounded_run(PAPER, commands)
    assert worst_v > 0.05  # sliding at 50 mm/s or faster: bristle time constant <= 0.2 ms


def test_paper_random_large_inputs_stay_bounded():
    rng = random.Random(7)
    _check_bounded_run(PAPER, [rng.uniform(-100.0, 100.0) for _ in range(3000)])


def test_px300_full_range_square_stays_bounded():
    # command +/-7.5 V through the chain = 0 / 150 V steps at the actuator
    commands = [7.5 if (k // 25) % 2 else -7.5 for k in range(2000)]
    _check_bounded_run(PX300, commands)


def test_advance_is_substep_consistent():
    """advance with n sub-steps over T equals n calls of one sub-step over T/n."""
    p = PAPER.model
    state = (1e-4, 2e-3, 3e-6)
    whole = advance(p.constants, state, 5.0, 0.0, PERIOD, 4)
    parts = state
    for _ in range(4):
        parts = advance(p.constants, parts, 5.0, 0.0, PERIOD / 4, 1)
    assert whole == pytest.approx(parts, rel=1e-14, abs=1e-20)
