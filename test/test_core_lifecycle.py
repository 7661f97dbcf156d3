"""What inactive means for the runtimes of the managed nodes (piezo_control.ros.lifecycle),
without ROS: the controller holds its safe output and the law waits, the plant's stage holds 0 V
and publishes nothing; parameter sets still apply; activation resumes bumplessly."""

from __future__ import annotations

import logging

import pytest
from test_core_controller_runtime import Harness, value

from piezo_control.plant.runtime import PlantRuntime
from piezo_control.safety.diagnostics import OK


def test_an_inactive_controller_holds_its_safe_output_and_resumes_from_it():
    h = Harness()
    for k in range(20):
        h.reference(k, 10e-6)
        h.sample(k, 0.0)
    running = h.sample(20, 0.0)
    assert running[1] != 0.0
    integrator, samples = value(running, "integrator"), h.rt.samples
    h.rt.deactivate()
    assert h.logged[-1] == (logging.INFO, "inactive: holding 0 V, the law waits")
    held = [h.sample(k, 0.0) for k in range(21, 40)]
    assert [o[1] for o in held] == [0.0] * len(held)
    assert all(value(o, "integrator") == integrator for o in held)  # no step, no learning
    assert all(value(o, "command") == 0.0 for o in held)  # controller_state says the output
    assert h.rt.samples == samples
    assert h.rt.check_watchdog() == 0.0  # said between samples too
    assert h.rt.report().message.startswith("inactive: holding 0 V, the law waits")
    h.rt.configure({"ki": 2e5})  # parameter sets still apply
    assert h.rt.config.law.ki == 2e5
    h.rt.activate()
    assert h.rt.check_watchdog() is None
    first = h.sample(40, 0.0)
    assert first[1] == pytest.approx(0.0, abs=1e-12)  # from the 0 V the stage got: no jump
    assert h.sample(41, 0.0)[1] > first[1]  # the law runs again
    assert h.rt.samples == samples + 2


def test_a_controller_made_inactive_outputs_its_safe_output_until_activated():
    h = Harness({"voltage_min": 1.0, "voltage_max": 5.0})
    h.rt.deactivate()
    h.reference(0, 10e-6)
    assert [h.sample(k, 0.0)[1] for k in range(3)] == [1.0] * 3
    assert h.rt.samples == 0
    h.rt.activate()
    assert h.sample(3, 0.0)[1] == pytest.approx(1.0, abs=1e-12)


def test_an_inactive_plant_holds_0V_ignores_commands_and_publishes_nothing():
    plant = PlantRuntime.of()
    reference = PlantRuntime.of()
    for k in range(5):
        plant.on_command(2.0, 0.0)
        reference.on_command(2.0, 0.0)
        assert plant.tick(k, 0.0, k) == reference.tick(k, 0.0, k)
    plant.deactivate()
    assert plant.ready_to_step  # nothing to wait for at a deadline
    for k in range(5, 10):
        plant.on_command(2.0, 0.0)  # ignored
        assert plant.tick(k, 0.0, k) is None
        assert plant.applied == 0.0
        reference.on_command(0.0, 0.0)
        reference.tick(k, 0.0, k)
    report = plant.report()
    assert report.level == OK and report.message == "inactive: the stage holds 0 V"
    plant.configure({"load_force": 0.1})  # parameter sets still apply
    reference.configure({"load_force": 0.1})
    plant.activate()
    assert not plant.ready_to_step  # waits for the first command again
    for k in range(10, 15):  # the stage moved on under 0 V meanwhile, as one held at 0 V
        plant.on_command(1.0, 0.0)
        reference.on_command(1.0, 0.0)
        assert plant.tick(k, 0.0, k) == reference.tick(k, 0.0, k)
