"""Core tests of the control laws (paper Section III) by hand: PI with anti-windup, the adaptive
command eq. (15), one adaptation step eq. (16)-(17), projections, sgn smoothing, dead zone,
parameter validation and atomic configure, the typed configuration, bumpless mode switches."""

from __future__ import annotations

import math
import random
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import pytest

from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig, Mode
from piezo_control.control.controller import Controller
from piezo_control.control.laws import LAWS, LawGains, LawSetting, LawStates
from piezo_control.control.laws.adaptive import (
    AdaptiveConfig,
    AdaptiveState,
    AdaptiveTerms,
    Estimates,
    Regressor,
    adaptive_command,
    smoothed_sign,
)
from piezo_control.control.laws.pi import PIConfig, PIState, pi_command
from piezo_control.control.layout import (
    GAINS_SIZE,
    STATE_SIZE,
    ControlGains,
    ControllerState,
    control_gains,
    pack_gains,
    store_state,
    unpack_gains,
    unpack_state,
)
from piezo_control.control.learning import LearningState
from piezo_control.control.step import filtered_velocity
from piezo_control.numerics.packing import layout, replacing
from piezo_control.params.config import Config, section, table
from piezo_control.params.spec import ParamSpec, validated
from piezo_control.references.waveforms import ReferencePoint

DT = 1e-3


# --------------------------------------------------------------------------------------------
# PI
# --------------------------------------------------------------------------------------------

def test_pi_output_by_hand():
    integrator = 0.0
    kp, ki = 12501.0, 4.17e6
    errors = [1e-6, 2e-6, -0.5e-6]
    integral = 0.0
    for e in errors:
        integral += ki * e * DT  # integrator holds volts: sum of ki e dt
        u, integrator = pi_command(integrator, e, kp, ki, DT, -7.5, 7.5)
        assert u == pytest.approx(kp * e + integral, rel=1e-12, abs=1e-15)
    # explicit numbers: integral = 4.17e6 * 1e-3 * (1 + 2 - 0.5) e-6 = 0.010425 V
    assert integrator == pytest.approx(0.010425, rel=1e-12)
    assert u == pytest.approx(12501.0 * -0.5e-6 + 0.010425, rel=1e-12)


def test_pi_anti_windup_exact():
    integrator = 0.0
    kp, ki, low, high = 2.0, 100.0, -1.0, 1.0
    # long saturated error: 20 V of proportional alone, for 5 s
    for _ in range(5000):
        u, integrator = pi_command(integrator, 10.0, kp, ki, DT, low, high)
        assert u == high
    assert integrator == 0.0  # every step would have gone deeper: none integrated
    # error reverses: leaves saturation on the first sample, exactly kp e + ki e dt
    u, integrator = pi_command(integrator, -0.1, kp, ki, DT, low, high)
    assert u == pytest.approx(2.0 * -0.1 + 100.0 * -0.1 * DT, rel=1e-14)  # -0.21 V


def test_pi_anti_windup_with_a_charged_integrator():
    integrator = 0.0
    kp, ki, low, high = 1.0, 1000.0, -1.0, 1.0
    # charge to 0.8 V with an unsaturated error: 0.1 * 1000 * 1e-3 = 0.1 V per sample
    for _ in range(8):
        _, integrator = pi_command(integrator, 0.1, kp, ki, DT, low, high)
    assert integrator == pytest.approx(0.8, rel=1e-12)
    # saturate hard for a long time: integrator frozen at 0.8
    for _ in range(3000):
        u, integrator = pi_command(integrator, 5.0, kp, ki, DT, low, high)
        assert u == high
    assert integrator == pytest.approx(0.8, rel=1e-12)
    # error -0.5: unsaturated = -0.5 + 0.8 - 0.5 = -0.2 -> out of saturation at once
    u, _ = pi_command(integrator, -0.5, kp, ki, DT, low, high)
    assert u == pytest.approx(-0.2, rel=1e-12)
    # a windup-free integrator moving the way out of saturation does integrate
    # (3 V: e.g. after a gain change, above the limit; -0.1 + 3.0 - 0.1 = 2.8 > high, step < 0)
    u, integrator = pi_command(3.0, -0.1, kp, ki, DT, low, high)
    assert u == high and integrator == pytest.approx(2.9, rel=1e-14)


def test_pi_output_limits_always_hold():
    rng = random.Random(3)
    integrator = 0.0
    for _ in range(5000):
        low = rng.uniform(-10.0, 0.0)
        high = low + rng.uniform(1e-3, 10.0)
        u, integrator = pi_command(integrator, rng.uniform(-1e-3, 1e-3), rng.uniform(0, 1e5),
                                   rng.uniform(0, 1e8), DT, low, high)
        assert low <= u <= high


# --------------------------------------------------------------------------------------------
# Adaptive law
# --------------------------------------------------------------------------------------------

class Law:
    """The adaptive law's estimates and terms carried from one adaptive_command to the next."""

    def __init__(self, estimates: Estimates) -> None:
        self.estimates = estimates
        self.terms = None

    def command(self, reference, x1, x2, gains, dt):
        u, self.terms, self.estimates = adaptive_command(self.estimates, reference, x1, x2,
                                                         gains, dt)
        return u


def cfg(voltage_min=-10.0, voltage_max=10.0, **changes):
    """The adaptive law's gains: the defaults with ``changes``, saturating at the limits."""
    return AdaptiveConfig.of(changes).gains(LawSetting(voltage_min, voltage_max))


REF = ReferencePoint(1e-5, 2e-4, -3e-3)
EST = Estimates(ke=0.5, theta0=0.2, theta1=1000.0, theta2=3.0, theta3=-0.1)


def test_adaptive_command_is_eq15_by_hand():
    k1, k2 = 11.0, 110.0
    x1, x2 = 1.2e-5, 1e-4
    law = Law(EST)
    u = law.command(REF, x1, x2, cfg(k1=k1, k2=k2), DT)
    z1 = x1 - REF.position                      # (11) = 2e-6
    z2 = x2 + k1 * z1 - REF.velocity            # (12) = -7.8e-5
    assert z1 == pytest.approx(2e-6) and z2 == pytest.approx(-7.8e-5)
    # (15): u = [k1^2 z1 - k1 z2 + xm'' - z1 - k2 z2 + th0 sgn x2 + th1 x1 + th2 x2 + th3] / KE
    expected = (k1**2 * z1 - k1 * z2 + REF.acceleration - z1 - k2 * z2
                + 0.2 * 1.0 + 1000.0 * x1 + 3.0 * x2 - 0.1) / 0.5
    assert u == pytest.approx(expected, rel=1e-12)
    # in numbers:
    # [2.42e-4 + 8.58e-4 - 3e-3 - 2e-6 + 8.58e-3 + 0.2 + 0.012 + 3e-4 - 0.1] / 0.5
    assert u == pytest.approx(0.237956, rel=1e-12)
    assert law.terms.z1 == pytest.approx(z1) and law.terms.z2 == pytest.approx(z2)
    assert law.terms.regressor == (1.0, x1, x2, 1.0)


def test_desired_regressor_takes_the_reference_in_place_of_the_measurement():
    k1, k2 = 11.0, 110.0
    x1, x2 = 1.2e-5, -1e-4  # measured velocity negative, reference velocity positive
    law = Law(EST)
    u = law.command(REF, x1, x2, cfg(k1=k1, k2=k2, regressor="desired"), DT)
    z1, z2 = x1 - REF.position, x2 + k1 * (x1 - REF.position) - REF.velocity
    # phi = (sgn xm', xm, xm', 1): 0.2 * 1 + 1000 * 1e-5 + 3 * 2e-4 - 0.1
    expected = (k1**2 * z1 - k1 * z2 + REF.acceleration - z1 - k2 * z2
                + 0.2 + 1000.0 * 1e-5 + 3.0 * 2e-4 - 0.1) / 0.5
    assert u == pytest.approx(expected, rel=1e-12)
    assert law.terms.regressor == (1.0, REF.position, REF.velocity, 1.0)


def test_adaptation_step_is_eq16_eq17_forward_euler():
    k1, k2 = 11.0, 110.0
    x1, x2 = 1.2e-5, -1e-4  # x2 < 0: sgn = -1
    betas = dict(beta_k=11.0, beta_0=1e5, beta_1=1e-3, beta_2=2.0, beta_3=5.0)
    law = Law(EST)
    u = law.command(REF, x1, x2, cfg(k1=k1, k2=k2, **betas), DT)
    z1 = x1 - REF.position
    z2 = x2 + k1 * z1 - REF.velocity  # -2.78e-4
    phi = (-1.0, x1, x2, 1.0)
    est = law.estimates
    assert est.ke == pytest.approx(0.5 + 11.0 * z2 * u * DT, rel=1e-13)        # (16)
    assert est.theta0 == pytest.approx(0.2 - 1e5 * z2 * phi[0] * DT, rel=1e-13)  # (17)
    assert est.theta1 == pytest.approx(1000.0 - 1e-3 * z2 * x1 * DT, rel=1e-13)
    assert est.theta2 == pytest.approx(3.0 - 2.0 * z2 * x2 * DT, rel=1e-13)
    assert est.theta3 == pytest.approx(-0.1 - 5.0 * z2 * DT, rel=1e-13)
    # signs: z2 < 0 and sgn x2 < 0 -> theta0 decreases by 1e5 * 2.78e-4 * 1e-3 = 0.0278
    assert est.theta0 == pytest.approx(0.2 - 0.0278, rel=1e-9)
    # the command used the estimates before the update
    expected_u = (k1**2 * z1 - k1 * z2 + REF.acceleration - z1 - k2 * z2
                  - 0.2 + 1000.0 * x1 + 3.0 * x2 - 0.1) / 0.5
    assert u == pytest.approx(expected_u, rel=1e-12)


def test_leakage_pulls_each_estimate_towards_its_initial_value():
    x1, x2 = 1.2e-5, -1e-4
    initial = dict(theta0_initial=0.1, theta1_initial=900.0, theta2_initial=2.0,
                   theta3_initial=0.0)
    law = Law(EST)  # estimates 0.2, 1000, 3, -0.1: each away from its initial value
    law.command(REF, x1, x2, cfg(beta_0=0.0, beta_3=0.0, leakage=4.0, **initial), DT)
    # no adaptation rate: theta_i' = -leakage (theta_i - theta_i_initial), one Euler step
    est = law.estimates
    assert est.theta0 == pytest.approx(0.2 - 4.0 * (0.2 - 0.1) * DT, rel=1e-13)
    assert est.theta1 == pytest.approx(1000.0 - 4.0 * (1000.0 - 900.0) * DT, rel=1e-13)
    assert est.theta2 == pytest.approx(3.0 - 4.0 * (3.0 - 2.0) * DT, rel=1e-13)
    assert est.theta3 == pytest.approx(-0.1 - 4.0 * (-0.1 - 0.0) * DT, rel=1e-13)


def test_ke_projection_floor_and_ceiling():
    law = Law(Estimates(ke=0.01))
    # z2 = x2 = -0.01, u = -(k1 + k2) z2 / ke = 121 V: KE_hat' = beta z2 u < 0, below the floor
    c = cfg(beta_k=1e6, ke_min=0.005, ke_max=1.0, voltage_min=-1e4, voltage_max=1e4)
    u = law.command(ReferencePoint(0.0, 0.0, 0.0), 0.0, -1e-2, c, DT)
    assert u > 0.0
    assert 0.01 + 1e6 * -1e-2 * u * DT < 0.005  # the raw Euler step would cross the floor
    assert law.estimates.ke == 0.005
    # ceiling: z2 = 0.01, u = (-(k1 + k2) z2 + th3) / ke = (-1.21 + 5) / 0.9 > 0
    law = Law(Estimates(ke=0.9, theta3=5.0))
    u = law.command(ReferencePoint(0.0, 0.0, 0.0), 0.0, 1e-2, c, DT)
    assert u == pytest.approx((-1.21 + 5.0) / 0.9, rel=1e-12)
    assert 0.9 + 1e6 * 1e-2 * u * DT > 1.0
    assert law.estimates.ke == 1.0


def test_theta_bounds():
    # |theta_i| <= theta_bound * max(1, |theta_i_initial|)
    c = cfg(beta_0=1e9, beta_3=1e9, theta_bound=2.0, theta0_initial=5.0, theta3_initial=0.1,
            voltage_min=-1e6, voltage_max=1e6)
    law = Law(Estimates(ke=1.0, theta0=5.0, theta3=0.1))
    law.command(ReferencePoint(0.0, 0.0, 0.0), 0.0, 1e-2, c, DT)  # z2 = 0.01 > 0: thetas fall
    assert law.estimates.theta0 == -10.0  # 2 * max(1, 5)
    assert law.estimates.theta3 == -2.0   # 2 * max(1, 0.1)
    law.command(ReferencePoint(0.0, 0.0, 0.0), 0.0, -1e-2, c, DT)  # sgn = -1, z2 < 0
    assert law.estimates.theta0 == -10.0  # -beta0 sgn(x2) z2 < 0 again
    assert law.estimates.theta3 == 2.0


@pytest.mark.parametrize("v, width, expected", [
    (0.0, 0.0, 0.0), (1e-9, 0.0, 1.0), (-1e-9, 0.0, -1.0),
    (2e-4, 1e-3, 0.2), (-5e-4, 1e-3, -0.5), (3e-3, 1e-3, 1.0), (-3e-3, 1e-3, -1.0),
])
def test_smoothed_sign(v, width, expected):
    assert smoothed_sign(v, width) == pytest.approx(expected, rel=1e-14)


def test_sgn_width_enters_eq15():
    law = Law(Estimates(ke=1.0, theta0=2.0))
    u = law.command(ReferencePoint(0.0, 0.0, 0.0), 0.0, 2e-4, cfg(sgn_width=1e-3), DT)
    z2 = 2e-4
    assert u == pytest.approx(-11.0 * z2 - 110.0 * z2 + 2.0 * 0.2, rel=1e-12)
    assert law.terms.regressor[0] == pytest.approx(0.2)


def test_dead_zone_pauses_adaptation():
    c = cfg(beta_k=10.0, beta_0=10.0, beta_1=10.0, beta_2=10.0, beta_3=10.0, dead_zone=1e-6)
    law = Law(EST)
    law.command(ReferencePoint(1e-5, 0.0, 0.0), 1e-5 + 0.9e-6, 1e-4, c, DT)  # |z1| < dead zone
    assert law.estimates == EST
    law.command(ReferencePoint(1e-5, 0.0, 0.0), 1e-5 + 1.1e-6, 1e-4, c, DT)
    assert law.estimates.theta3 != EST.theta3 and law.estimates.ke != EST.ke


def test_saturation_pauses_adaptation():
    c = cfg(beta_k=10.0, beta_0=10.0, beta_1=10.0, beta_2=10.0, beta_3=10.0,
            voltage_min=-0.1, voltage_max=0.1)
    law = Law(EST)
    u = law.command(REF, 1.2e-5, 1e-4, c, DT)  # unsaturated 0.237 V > 0.1
    assert u == 0.1
    assert law.estimates == EST


def test_velocity_estimator_by_hand():
    alpha = 1.0 - math.exp(-2.0 * math.pi * 200.0 * DT)
    v1 = alpha * (3e-6 - 1e-6) / DT
    assert filtered_velocity(0.0, 1e-6, 3e-6, DT, 200.0) == pytest.approx(v1, rel=1e-13)
    v2 = v1 + alpha * ((2e-6 - 3e-6) / DT - v1)
    assert filtered_velocity(v1, 3e-6, 2e-6, DT, 200.0) == pytest.approx(v2, rel=1e-13)
    # in the controller: the first sample has nothing to difference yet
    ctl = Controller({"velocity_cutoff": 200.0})
    for x1, expected in ((1e-6, 0.0), (3e-6, v1), (2e-6, v2)):
        ctl.step(ReferencePoint(0.0, 0.0, 0.0), x1, DT)
        assert ctl.state()["velocity"] == pytest.approx(expected, rel=1e-13, abs=0.0)


# --------------------------------------------------------------------------------------------
# Parameters, configure atomicity
# --------------------------------------------------------------------------------------------

BAD_VALUES = [
    ("kp", math.nan), ("ki", math.inf), ("k1", -math.inf), ("kp", "12"), ("k2", True),
    ("mode", "pid"), ("mode", 1.0), ("k1", 0.0), ("kp", -1.0), ("dead_zone", 2.0),
    ("voltage_min", -5.0), ("voltage_max", 5.0), ("period", 0.002),
]


@pytest.mark.parametrize("name, value", BAD_VALUES)
def test_configure_refuses_bad_values_atomically(name, value):
    ctl = Controller({"kp": 1.0, "ki": 2.0})
    before, state = ctl.config, ctl.state()
    with pytest.raises(ValueError, match=name):
        ctl.configure({"kp": 5.0, "ki": 7.0, "mode": "adaptive", name: value})
    assert ctl.config == before and ctl.state() == state


def test_configure_unknown_name_and_cross_checks():
    ctl = Controller()
    before = ctl.config
    with pytest.raises(ValueError, match="bogus"):
        ctl.configure({"kp": 5.0, "bogus": 1.0})
    with pytest.raises(ValueError, match="ke_initial"):
        ctl.configure({"kp": 5.0, "ke_min": 2.0})  # ke_initial = 1 no longer in [ke_min, ke_max]
    assert ctl.config == before
    ctl.configure({"kp": 5, "ki": 7.5})  # int accepted for a float
    assert ctl.config.laws.pi.kp == 5.0 and isinstance(ctl.config.laws.pi.kp, float)
    assert ctl.config.laws.pi.ki == 7.5


def test_construction_allows_read_only_and_checks_limits():
    ctl = Controller({"voltage_min": -7.5, "voltage_max": 7.5})
    assert (ctl.config.voltage_min, ctl.config.voltage_max) == (-7.5, 7.5)
    with pytest.raises(ValueError, match="voltage_min"):
        Controller({"voltage_min": 1.0, "voltage_max": 1.0})


def test_param_spec_validate_and_describe():
    spec = ParamSpec("gain", 1.0, "V/m", "a gain", 0.0, 10.0)
    assert spec.validate(3) == 3.0
    assert "[V/m]" in spec.describe() and "range [0, 10]" in spec.describe()
    for bad in (math.nan, 11.0, -0.1, "1", False):
        with pytest.raises(ValueError, match="gain"):
            spec.validate(bad)
    assert validated(CONTROLLER_PARAMS, {"voltage_min": -1.0}, allow_read_only=True) == {
        "voltage_min": -1.0}


def test_the_controller_table_is_the_common_parameters_with_each_laws_in_place():
    assert list(CONTROLLER_PARAMS) == [
        "mode", "kp", "ki", "k1", "k2", "beta_k", "beta_0", "beta_1", "beta_2", "beta_3",
        "ke_initial", "theta0_initial", "theta1_initial", "theta2_initial", "theta3_initial",
        "ke_min", "ke_max", "theta_bound", "leakage", "regressor", "sgn_width", "dead_zone",
        "learning", "learning_period", "learning_gain", "learning_lead", "learning_cutoff",
        "learning_bound", "learning_forgetting", "learning_filter_frequency",
        "learning_filter_damping", "learning_adaptation", "feedforward", "feedforward_radius",
        "feedforward_lead", "feedforward_bias", *(f"feedforward_weight_{i}" for i in range(8)),
        "feedforward_bristle_stiffness", "feedforward_bristle_damping", "feedforward_coulomb",
        "feedforward_stiction", "feedforward_stribeck_velocity",
        "notch_frequency", "notch_quality", "forecast_horizon", "forecast_period",
        "velocity_cutoff", "period", "displacement_timeout", "start_ramp", "voltage_min",
        "voltage_max", "joint", "joints", "coupling"]
    assert list(table(PIConfig)) == ["kp", "ki"]
    assert table(AdaptiveConfig).items() <= CONTROLLER_PARAMS.items()
    assert CONTROLLER_PARAMS["mode"].choices == ("pi", "adaptive")
    mode = CONTROLLER_PARAMS["mode"].default
    assert mode == "pi" and type(mode) is str  # ROS declares a plain string
    assert CONTROLLER_PARAMS["regressor"].choices == ("measured", "desired")


def test_the_configuration_is_typed_and_gives_back_its_values():
    config = ControllerConfig.of({"mode": "adaptive", "regressor": "desired", "kp": 3, "ki": 0,
                                  "voltage_max": 7.5})
    assert config.mode is Mode.ADAPTIVE and config.laws.adaptive.regressor is Regressor.DESIRED
    assert config.laws.pi == PIConfig(kp=3.0, ki=0.0) and isinstance(config.laws.pi.kp, float)
    values = config.values()
    assert list(values) == list(CONTROLLER_PARAMS)
    assert values["mode"] == "adaptive" and type(values["mode"]) is str
    assert ControllerConfig.of(values) == config
    assert config.safe_output == 0.0
    assert ControllerConfig.of({"voltage_min": 1.0, "voltage_max": 5.0}).safe_output == 1.0


def test_the_compiled_gains_are_derived_from_the_configuration():
    config = ControllerConfig.of({"mode": "adaptive", "kp": 2.0, "ki": 3.0, "beta_1": 4.0,
                                  "theta_bound": 2.0, "theta1_initial": 5.0,
                                  "voltage_min": -7.5})
    gains = control_gains(config)
    assert gains.mode == Mode.ADAPTIVE.index and gains.laws.pi == (2.0, 3.0)
    assert (gains.voltage_min, gains.laws.adaptive.voltage_min) == (-7.5, -7.5)
    assert gains.laws.adaptive.betas == (0.0, 4.0, 0.0, 0.0)
    assert gains.laws.adaptive.limits == (2.0, 10.0, 2.0, 2.0)  # theta_bound * max(1, |initial|)
    assert config.laws.adaptive.limit(1) == 10.0


def test_the_array_layouts_across_the_numba_boundary_round_trip():
    distinct = {"mode": "adaptive", "kp": 1.0, "ki": 2.0, "k1": 3.0, "k2": 4.0, "beta_k": 5.0,
                "beta_0": 6.0, "beta_1": 7.0, "beta_2": 8.0, "beta_3": 9.0, "ke_initial": 10.0,
                "ke_min": 0.5, "ke_max": 20.0, "theta0_initial": 11.0, "theta1_initial": 12.0,
                "theta2_initial": 13.0, "theta3_initial": 14.0, "theta_bound": 100.0,
                "leakage": 15.0, "regressor": "desired", "sgn_width": 16.0, "dead_zone": 0.017,
                "velocity_cutoff": 18.0, "voltage_min": -19.0, "voltage_max": 21.0,
                "learning": "repetitive", "learning_period": 0.5, "learning_gain": 0.9,
                "learning_lead": 0.002, "learning_cutoff": 80.0, "learning_bound": 1e-5,
                "learning_forgetting": 0.99, "feedforward": "hysteresis",
                "feedforward_radius": 1e-6, "feedforward_lead": 0.003, "feedforward_bias": 0.4,
                **{f"feedforward_weight_{i}": 100.0 * (i + 1) for i in range(8)},
                "feedforward_bristle_stiffness": 900.0, "feedforward_bristle_damping": 901.0,
                "feedforward_coulomb": 902.0, "feedforward_stiction": 903.0,
                "feedforward_stribeck_velocity": 0.904,
                "notch_frequency": 170.0, "notch_quality": 3.0}
    config = ControllerConfig.of(distinct)
    def round_trip(gains):
        return unpack_gains(pack_gains(gains))

    assert round_trip(control_gains(config)) == control_gains(config)
    assert round_trip(control_gains(config, 0.25, 77.0)) == control_gains(config, 0.25, 77.0)
    lugre = ControllerConfig.of({**distinct, "feedforward": "lugre"})
    assert round_trip(control_gains(lugre)) == control_gains(lugre)
    assert control_gains(config).laws.adaptive.friction_term
    assert not control_gains(lugre).laws.adaptive.friction_term  # the feedforward carries it
    laws = LawStates(PIState(2.0), AdaptiveState(AdaptiveTerms(3.0, 4.0, (5.0, 6.0, 7.0, 8.0)),
                                                 Estimates(9.0, 10.0, 11.0, 12.0, 13.0)))
    state = ControllerState(True, 1.0, laws, 14.0,
                            ReferencePoint(15.0, 16.0, 17.0), 18.0,
                            LearningState(19.0, 20.0, 21.0, 22.0, 23.0, 24.0),
                            tuple(float(i) for i in range(25, 33)), 33.0, 34.0, (35.0, 36.0))
    stored = np.zeros(STATE_SIZE)
    store_state(state, stored)
    assert unpack_state(stored) == state
    assert stored.tolist() == [1.0, *range(1, STATE_SIZE)]


class Inner(NamedTuple):
    flag: bool
    count: int
    pair: tuple[float, float]


class Outer(NamedTuple):
    x: float
    inner: Inner
    rows: tuple[Inner, Inner]
    last: float


class OuterAndOneMore(NamedTuple):  # Outer with a field added: the layout grows by it
    x: float
    inner: Inner
    added: float
    rows: tuple[Inner, Inner]
    last: float


def test_a_layout_is_written_from_the_fields_and_round_trips():
    value = Outer(1.5, Inner(True, 7, (2.5, -3.5)),
                  (Inner(False, -2, (4.0, 5.0)), Inner(True, 0, (6.0, math.inf))), 8.0)
    outer = layout(Outer)
    assert outer.size == 1 + 4 + 2 * 4 + 1
    packed = outer.pack(value)
    assert packed.tolist() == [1.5, 1.0, 7.0, 2.5, -3.5, 0.0, -2.0, 4.0, 5.0, 1.0, 0.0, 6.0,
                               math.inf, 8.0]
    stored = np.zeros(outer.size)
    outer.store(value, stored)
    assert stored.tolist() == packed.tolist()
    assert outer.unpack(packed) == value
    assert type(outer.unpack(packed).rows[1].count) is int
    assert not outer.finite(value) and outer.finite(value._replace(rows=value.rows[:1] * 2))
    grown = layout(OuterAndOneMore)
    more = OuterAndOneMore(value.x, value.inner, 9.0, value.rows, value.last)
    assert grown.size == outer.size + 1
    assert grown.unpack(grown.pack(more)) == more
    assert grown.pack(more).tolist() == [*packed[:5], 9.0, *packed[5:]]
    assert replacing(Outer, "last", "x")(value, 10.0, 11.0) == value._replace(x=11.0, last=10.0)
    with pytest.raises(TypeError, match="fixed-length"):
        layout(NamedTuple("Open", [("values", tuple[float, ...])]))


def test_the_laws_gains_and_states_are_laid_out_in_the_registry_order():
    assert ControlGains._fields[4] == ControllerState._fields[2] == "laws"
    assert LawGains._fields == LawStates._fields == tuple(law.name for law in LAWS)
    assert [law.name for law in LAWS] == [mode.value for mode in Mode]
    assert LawStates(*(section.initial_state() for section in ControllerConfig().law_sections))
    assert GAINS_SIZE == len(pack_gains(control_gains(ControllerConfig())))


def test_a_set_is_validated_once(monkeypatch):
    ctl = Controller()
    checked = []
    validate = ParamSpec.validate
    monkeypatch.setattr(ParamSpec, "validate",
                        lambda spec, value: checked.append(spec.name) or validate(spec, value))
    ctl.configure({"kp": 5.0, "mode": "adaptive"})
    assert sorted(checked) == ["kp", "mode"]
    assert ctl.config.mode is Mode.ADAPTIVE and ctl.config.laws.pi.kp == 5.0


def test_read_only_parameters_are_set_at_launch_only():
    config = ControllerConfig.of({"period": 0.002})
    assert config.period == 0.002
    with pytest.raises(ValueError, match="period is read-only"):
        config.with_changes({"period": 0.001})
    assert config.with_changes({"kp": 1.0}).period == 0.002


@pytest.mark.parametrize("changes", [
    {"kp": 5.0, "ki": 1e3},  # one section
    {"mode": "adaptive", "k1": 50.0, "notch_frequency": 160.0, "learning": "repetitive"},
    {"velocity_cutoff": 300.0},  # the top level
    {},
])
def test_a_set_rebuilds_what_it_changes_and_equals_a_configuration_of_all_values(changes):
    old = ControllerConfig.of({"mode": "pi", "kp": 2.0})
    new = old.with_changes(changes)
    assert new == ControllerConfig.of({**old.values(), **changes})
    assert new.laws.adaptive is old.laws.adaptive or "k1" in changes  # a section nothing in is kept
    with pytest.raises(ValueError, match="Nyquist"):  # the checks across sections still run
        old.with_changes({**changes, "notch_frequency": 600.0})


def test_a_parameter_in_two_sections_is_refused():
    @dataclass(frozen=True)
    class Twice(Config):
        first: PIConfig = section(PIConfig)
        second: PIConfig = section(PIConfig)

    with pytest.raises(TypeError, match="parameter ki, kp twice"):
        table(Twice)


def test_controller_output_is_always_finite_and_in_limits():
    rng = random.Random(11)
    ctl = Controller({"mode": "adaptive", "voltage_min": -7.5, "voltage_max": 7.5,
                      "beta_k": 1e3, "beta_0": 1e5, "beta_3": 1e3, "ke_min": 1e-6,
                      "ke_initial": 1e-3})
    for k in range(3000):
        ref = ReferencePoint(rng.uniform(-1e-4, 1e-4), rng.uniform(-1e-2, 1e-2),
                             rng.uniform(-1.0, 1.0))
        u = ctl.step(ref, rng.uniform(-1.2e-4, 1.2e-4), DT)
        assert math.isfinite(u) and -7.5 <= u <= 7.5
        if k == 1500:
            ctl.configure({"mode": "pi", "kp": 1e5, "ki": 1e7})


# --------------------------------------------------------------------------------------------
# Bumpless mode switch
# --------------------------------------------------------------------------------------------

ADAPTIVE = {"k1": 11.0, "k2": 110.0, "beta_k": 11.0, "beta_0": 1e3, "beta_1": 1e-3,
            "beta_2": 1e-3, "beta_3": 1e2, "ke_initial": 2.0, "theta0_initial": 0.05,
            "theta1_initial": 300.0}


def test_bumpless_pi_to_adaptive():
    ctl = Controller({"kp": 12501.0, "ki": 4.17e6, **ADAPTIVE})
    ref, x1 = ReferencePoint(3e-5, 1e-4, -2e-3), 2.9e-5
    for _ in range(20):
        before = ctl.step(ref, x1, DT)
    assert -10.0 < before < 10.0 and ctl.state()["integrator"] != 0.0
    ctl.configure({"mode": "adaptive"})
    after = ctl.step(ref, x1, DT)
    assert after == pytest.approx(before, abs=1e-12)


def test_bumpless_adaptive_to_pi():
    """After the switch the PI output for the same inputs must equal the last adaptive output
    (the seeded integrator allows for the ki e dt that the first PI step adds)."""
    ctl = Controller({"mode": "adaptive", "kp": 12501.0, "ki": 4.17e6, **ADAPTIVE})
    ref, x1 = ReferencePoint(3e-5, 1e-4, -2e-3), 2.9e-5
    for _ in range(20):
        before = ctl.step(ref, x1, DT)
    assert -10.0 < before < 10.0
    ctl.configure({"mode": "pi"})
    after = ctl.step(ref, x1, DT)
    assert after == pytest.approx(before, abs=1e-12)


def test_bumpless_adaptive_to_pi_without_integral_gain():
    ctl = Controller({"mode": "adaptive", "kp": 12501.0, "ki": 0.0, **ADAPTIVE})
    ref, x1 = ReferencePoint(3e-5, 1e-4, -2e-3), 2.9e-5
    for _ in range(20):
        before = ctl.step(ref, x1, DT)
    ctl.configure({"mode": "pi"})
    assert ctl.step(ref, x1, DT) == pytest.approx(before, abs=1e-12)
