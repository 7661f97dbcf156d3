"""The LuGre friction feedforward eq. (H3)-(H4), in the offline core: its bristle state against
the stage's own, its identification, the controller's rules for it, and the step it is for."""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.analysis.identify import fit_lugre
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.control.config import ControllerConfig
from piezo_control.control.controller import Controller
from piezo_control.control.feedforward import bristle_step, bristle_trajectory
from piezo_control.params.files import config_parameters
from piezo_control.plant.models.family import X, Z
from piezo_control.plant.presets import PX300
from piezo_control.plant.stage import Stage
from piezo_control.references.waveforms import Waveform

DT = 1e-3
LUGRE = PX300.model
NEWTONS_PER_COMMAND_VOLT = LUGRE.force_per_volt * PX300.chain.amplifier.gain
EXACT = {  # px300's own friction in volts of command
    "feedforward_bristle_stiffness": LUGRE.sigma0 / NEWTONS_PER_COMMAND_VOLT,
    "feedforward_bristle_damping": LUGRE.sigma1 / NEWTONS_PER_COMMAND_VOLT,
    "feedforward_coulomb": LUGRE.coulomb_force / NEWTONS_PER_COMMAND_VOLT,
    "feedforward_stiction": LUGRE.stiction_force / NEWTONS_PER_COMMAND_VOLT,
    "feedforward_stribeck_velocity": LUGRE.stribeck_velocity,
}
DEMO = config_parameters("px300_demo.yaml", "controller")
SQUARE = Waveform("square", 25e-6, 25e-6, 1.0, 0.01)  # 0-50 um, 10 ms edges


def friction_gains(**values):
    return ControllerConfig.of({"mode": "adaptive", "feedforward": "lugre", **EXACT,
                                **values}).feedforward.gains(0.0)


def test_the_bristle_step_solves_eq_3_exactly_for_a_constant_velocity():
    g = friction_gains()
    for z0 in (-1.5e-5, 0.0, 8e-6):
        for v in (-2e-3, 3e-5, 5e-4):
            z, rate = bristle_step(g, z0, v * DT, DT)
            euler, h = z0, DT / 100_000
            for _ in range(100_000):
                friction = g.friction[2] + (g.friction[3] - g.friction[2]) * math.exp(
                    -(v / g.friction[4]) ** 2)
                euler += h * (v - g.friction[0] * abs(v) * euler / friction)
            assert z == pytest.approx(euler, rel=1e-4, abs=1e-12)
            assert rate == pytest.approx((z - z0) / DT)
    assert bristle_step(g, 7e-6, 0.0, DT) == (7e-6, 0.0)  # at rest z holds


def test_driven_by_the_stages_motion_it_follows_the_stages_own_bristles():
    stage = Stage(PX300)
    t = np.arange(3000) * DT
    command = 6.0 * np.sin(2 * math.pi * t) + 0.4 * np.sin(2 * math.pi * 23.0 * t)
    x, z = np.empty(t.size), np.empty(t.size)
    for k, u in enumerate(command):
        x[k], z[k] = stage.state[X], stage.state[Z]
        stage.step(u, DT)
    velocity = np.concatenate([[0.0], np.diff(x) / DT])  # each sample's mean velocity
    modelled, _ = bristle_trajectory(friction_gains(), velocity, DT)
    presliding = LUGRE.stiction_force / LUGRE.sigma0
    assert np.abs(z).max() > 0.9 * LUGRE.coulomb_force / LUGRE.sigma0  # it slides both ways
    assert np.abs(modelled - z)[500:].max() < 0.02 * presliding


def test_identification_recovers_px300s_friction_from_slow_sines():
    t = np.arange(3000) * DT
    command = np.concatenate([7.0 * np.sin(2 * math.pi * t), 3.0 * np.sin(2 * math.pi * t)])
    stage, measured = Stage(PX300), np.empty(command.size)
    for k, u in enumerate(command):
        measured[k] = stage.measure()  # through the 12-bit A/D
        stage.step(u, DT)
    fitted = fit_lugre(np.arange(command.size) * DT, measured, command, skip=1000)
    truth = {name.removeprefix("feedforward_"): value for name, value in EXACT.items()}
    assert fitted.bristle_stiffness == pytest.approx(truth["bristle_stiffness"], rel=0.03)
    assert fitted.coulomb == pytest.approx(truth["coulomb"], rel=0.03)
    assert fitted.stiction == pytest.approx(truth["stiction"], rel=0.05)
    assert fitted.stribeck_velocity == pytest.approx(truth["stribeck_velocity"], rel=0.1)
    assert fitted.fit_rms < 5e-3  # [V]
    Controller({**DEMO, **fitted.parameters()})  # parameters the controller takes


def test_the_controller_refuses_lugre_without_its_parameters_or_under_pi():
    controller = Controller({"mode": "adaptive"})
    with pytest.raises(ValueError, match="feedforward_bristle_stiffness"):
        controller.configure({"feedforward": "lugre"})
    controller.configure({"feedforward": "lugre", **EXACT})
    with pytest.raises(ValueError, match="needs mode adaptive"):
        controller.configure({"mode": "pi"})
    assert controller.config.mode == "adaptive"  # nothing changed
    controller.configure({"mode": "pi", "feedforward": "none"})  # together they are taken


def test_after_a_step_it_knows_what_the_hysteresis_inverse_does_not():
    """Learning off: on the square the inverse Prandtl-Ishlinskii model makes the law worse (the
    stage rings after each edge and settles off the branch it assumes); the friction of the
    measured motion makes it better, and meets its target: at most half the error of the first
    offline sweep's gains (750 nm, experiments.beyond.SWEEP_GAINS)."""
    alone, hysteresis, lugre = (
        simulate(Scenario(PX300, {**DEMO, "learning": "none", "feedforward": feedforward},
                          SQUARE, 5.0)) for feedforward in ("none", "hysteresis", "lugre"))
    rms = [float(np.sqrt(np.mean((r.reference - r.displacement)[-1000:] ** 2)))
           for r in (alone, hysteresis, lugre)]
    assert rms[1] > 2.0 * rms[0]  # measured 3346 against 1059 nm
    assert rms[2] < 750e-9 < rms[0]  # measured 512 nm


def test_switching_to_it_mid_motion_keeps_the_output():
    controller = Controller({**DEMO, "learning": "none", "feedforward": "hysteresis"})
    sine = Waveform("sine", 20e-6, 0.0, 1.0)
    controller.follow_reference(sine)
    stage = Stage(PX300)
    for k in range(1300):  # on the way down, past a reversal
        command = controller.step(tuple(sine.evaluate(k * DT)), stage.measure(), DT)
        stage.step(command, DT)
    controller.configure({"feedforward": "lugre"})
    switched = controller.step(tuple(sine.evaluate(1300 * DT)), stage.measure(), DT)
    assert abs(switched - command) < 0.02  # [V]; a sample of the sine moves it by 0.004 V
