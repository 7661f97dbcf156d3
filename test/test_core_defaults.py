"""The defaults do something: every node with no parameter file closes a stable loop on the
default plant that tracks the default reference, and a controller that cannot act says so."""

from __future__ import annotations

import logging

import numpy as np

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.control.config import ControllerConfig
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.plant.config import PlantConfig
from piezo_control.references.config import ReferenceConfig


def test_the_defaults_close_a_stable_loop_that_tracks():
    plant, reference, controller = PlantConfig.of(), ReferenceConfig.of(), ControllerConfig.of()
    amplitude = reference.amplitude
    assert amplitude > 0.0 and reference.frequency > 0.0  # a reference that moves
    run = simulate(Scenario(plant.model(), {}, reference.wave, 4.0, plant.period))
    after = run.time >= 1.0 / reference.frequency  # past the first period
    error = run.reference[after] - run.displacement[after]
    # PI lags a 1 Hz sine: about 11 % of the amplitude RMS, steady from the second period on
    assert np.sqrt(np.mean(error**2)) < 0.15 * amplitude
    assert np.ptp(run.displacement[after]) > 1.8 * amplitude
    # stable: the last period's error no larger than the second's
    period = round(1.0 / (reference.frequency * plant.period))
    assert np.max(np.abs(error[-period:])) <= 1.05 * np.max(np.abs(error[:period]))
    assert controller.voltage_min <= run.command.min() and run.command.max() <= (
        controller.voltage_max)


def test_a_controller_that_cannot_act_says_so_once_and_again_after_a_change():
    logged: list[tuple[int, str]] = []
    runtime = ControllerRuntime.of({"kp": 0.0, "ki": 0.0}, sim_time=False, clock=lambda: 0.0,
                                   listening=lambda: True,
                                   log=lambda level, text: logged.append((level, text)))

    def said() -> list[tuple[int, str]]:  # what it says of acting (each accepted set is logged too)
        return [(level, text) for level, text in logged if not text.startswith("set ")]

    assert said() == [(logging.WARNING,
                       "the controller cannot act: kp = ki = 0: the PI law outputs 0 V"
                       " (set the gains)")]
    runtime.configure({"velocity_cutoff": 50.0})  # still inert: nothing new to say
    assert len(said()) == 1
    runtime.configure({"ki": 1e5})
    assert said()[-1] == (logging.INFO, "the controller acts again: pi law")
    runtime.configure({"ki": 0.0})
    assert said()[-1][0] == logging.WARNING and len(said()) == 3
    runtime.configure({"mode": "adaptive"})  # the adaptive law acts with its own gains
    assert said()[-1] == (logging.INFO, "the controller acts again: adaptive law")
    assert [text for _, text in said() if "cannot" in text] == [said()[0][1], said()[2][1]]


def test_the_default_controller_acts():
    logged: list[tuple[int, str]] = []
    ControllerRuntime.of(None, sim_time=False, clock=lambda: 0.0, listening=lambda: True,
                         log=lambda level, text: logged.append((level, text)))
    assert logged == []
