"""Core tests of the command forecast, eq. (P1) (piezo_control.control.forecast): what the
controller predicts, how the plant pairs a prediction with a late sample, and what it buys when
the controller's answers stall."""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.control.controller import Controller
from piezo_control.control.reference_buffer import MAX_EXTRAPOLATION, ReferenceBuffer
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.files import config_parameters
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.references.waveforms import Waveform
from piezo_control.safety.command_input import CommandInput, ForecastInput

DT = 1e-3
STAMP = 1_000_000  # [ns] a period
DEMO = config_parameters("px300_demo.yaml", "controller")


def contents(commands: list[float], joint: str = "stage") -> tuple:
    return [joint], [STAMP * (j + 1) for j in range(len(commands))], commands


def test_the_plant_takes_the_prediction_of_the_late_sample_by_its_stamp():
    forecast = ForecastInput("stage", DT)
    forecast.receive(5 * STAMP, lambda: contents([1.0, 2.0, 3.0]))
    assert [forecast.command_for(k * STAMP) for k in range(5, 10)] == [None, 1.0, 2.0, 3.0, None]
    forecast.receive(4 * STAMP, lambda: contents([9.0, 9.0]))  # older than the one held
    assert forecast.command_for(6 * STAMP) == 1.0
    forecast.receive(6 * STAMP, lambda: contents([4.0]))
    assert forecast.command_for(7 * STAMP) == 4.0 and forecast.dropped == 0


@pytest.mark.parametrize("bad", [
    contents([1.0], joint="other"), contents([1.0, math.nan]), (["stage"], [2, 1], [1.0, 2.0]),
    (["stage"], [0], [1.0]), (["stage"], [STAMP], [1.0, 2.0]), (["stage"], [], [])])
def test_a_forecast_that_cannot_be_followed_is_counted_and_never_applied(bad):
    forecast = ForecastInput("stage", DT)
    forecast.receive(0, lambda: bad)
    assert forecast.command_for(STAMP) is None and forecast.dropped == 1


def test_a_malformed_forecast_is_counted_when_it_is_read():
    def malformed() -> tuple:
        raise ValueError("message ends inside a field")

    forecast = ForecastInput("stage", DT)
    forecast.receive(0, malformed)
    assert forecast.command_for(STAMP) is None and forecast.dropped == 1


def test_only_a_late_command_is_replaced_and_the_watchdog_still_gives_0_v():
    cmd = CommandInput(timeout=0.01, joint="stage", period=DT)
    cmd.sampled(0)
    cmd.receive(1.0, 0.0)
    cmd.forecast.receive(0, lambda: contents([2.0, 3.0]))
    assert cmd.take(0.001) == 1.0  # the command came: the forecast is not used
    cmd.sampled(STAMP)  # its command is late: sample 0's forecast has one for it
    assert cmd.take(0.002) == 2.0 and (cmd.stale, cmd.forecasted) == (1, 1)
    cmd.sampled(2 * STAMP)
    assert cmd.take(0.02) == 0.0  # no command for longer than the timeout
    assert cmd.report().values["forecast_steps"] == "1"


def test_the_lookahead_interpolates_the_preview_extrapolates_briefly_then_holds():
    wave = Waveform("sine", 50e-6, 0.0, 1.0)
    buffer = ReferenceBuffer()
    for k in range(0, 12, 2):  # a reference every 2 ms up to 10 ms
        buffer.add(k * STAMP, tuple(wave.evaluate(k * DT)))
    out = np.empty((15, 3))
    assert buffer.ahead(0, STAMP, out)
    expected = [tuple(wave.evaluate((j + 1) * DT)) for j in range(10)]
    np.testing.assert_allclose(out[:10], expected, rtol=0, atol=1e-12)
    held = np.array(wave.evaluate(0.010 + MAX_EXTRAPOLATION))
    np.testing.assert_allclose(out[12:, 0], held[0], rtol=1e-3)  # advanced 2 ms, then held
    assert buffer.at(3 * STAMP) is not None  # the lookahead forgot nothing


def test_the_forecast_changes_nothing_and_holds_the_limits():
    law = Controller({**DEMO, "learning": "none"})
    for k in range(200):
        law.step(tuple(Waveform("sine", 50e-6, 0.0, 1.0).evaluate(k * DT)), 0.0, DT)
    state, memory = law.state_values(), law.memory.copy()
    far = np.tile([1.0, 0.0, 0.0], (20, 1))  # 1 m away: the law saturates
    commands = law.forecast(far)
    assert law.state_values() == state and np.array_equal(law.memory, memory)
    assert np.all(commands <= law.config.voltage_max) and np.all(
        commands >= law.config.voltage_min) and commands[-1] == law.config.voltage_max


def run_with_stall(horizon: float, stall_at: int, stall: int, wave: Waveform,
                   samples: int) -> tuple[np.ndarray, list[float]]:
    """The two runtimes in a loop on ``wave`` (learning off), the controller's answers to the
    ``stall`` samples from ``stall_at`` delivered only after them, as when its process stalls:
    the tracking error [m] of each sample and every command the stage held."""
    controller = ControllerRuntime.of({**DEMO, "learning": "none", "forecast_horizon": horizon},
                                      sim_time=False, clock=lambda: 0.0, listening=lambda: True)
    plant = PlantRuntime.of({"preset": "px300"})
    preview = 30  # the demo generator's, 30 ms: the forecast's horizon
    for k in range(preview):
        controller.on_reference(k * STAMP, ["stage"], ([x] for x in wave.evaluate(k * DT)))
    late, error, held = [], np.empty(samples), []
    for k in range(samples):
        stamp = k * STAMP
        controller.on_reference(stamp + preview * STAMP, ["stage"],
                                ([x] for x in wave.evaluate(k * DT + preview * DT)))
        if k == stall_at + stall:  # the controller runs again: its answers come late
            for answer in late:
                answer()
        x1 = plant.tick(k, k * DT, stamp)
        held.append(plant.applied)
        error[k] = wave.evaluate(k * DT).position - x1
        _, command, _ = controller.on_displacement(stamp, ["stage"], (x1,))
        forecast = controller.forecast(stamp)

        def answer(command: float = command, forecast: tuple | None = forecast,
                   stamp: int = stamp) -> None:
            plant.on_command(command, stamp * 1e-9)  # the watchdog's clock: on time
            if forecast is not None:
                plant.on_forecast(stamp, lambda: (["stage"], *forecast))

        if stall_at <= k < stall_at + stall:
            late.append(answer)
        else:
            answer()
    return error, held


def test_stepping_on_the_forecast_takes_back_what_a_stalled_controller_costs():
    """A 10 ms stall at a corner of the 10 Hz triangle: held, the stage stands still while the
    reference turns; on the forecast, it follows as if there had been no stall."""
    wave, corner, window = Waveform("triangle", 50e-6, 0.0, 10.0, 0.01), 1250, slice(1250, 1350)
    rms = {}
    for name, horizon, stall in (("none", 0.03, 0), ("held", 0.0, 10), ("forecast", 0.03, 10)):
        error, held = run_with_stall(horizon, corner, stall, wave, 1400)
        rms[name] = float(np.sqrt(np.mean(error[window] ** 2)))
        assert max(map(abs, held)) <= 7.5
    assert rms["held"] > 3.0 * rms["none"]  # 3.6 against 1.05 um (learning off)
    assert rms["forecast"] < 1.1 * rms["none"]


def test_a_forecast_follows_a_command_once_every_forecast_period_and_only_in_real_time():
    def forecasts(values: dict, sim_time: bool = False) -> list[int]:
        runtime = ControllerRuntime.of({**DEMO, "start_ramp": 0.0, **values}, sim_time=sim_time,
                                       clock=lambda: 0.0, listening=lambda: True)
        made = []
        for k in range(25):
            runtime.on_reference(k * STAMP, ["stage"], ([0.0], [0.0], [0.0]))
            runtime.on_displacement(k * STAMP, ["stage"], (0.0,))
            if (forecast := runtime.forecast(k * STAMP)) is not None:
                made.append(k)
                assert forecast[0] == [STAMP * (j + 1) for j in range(30)]
        return made

    assert forecasts({}) == [0, 10, 20]
    assert forecasts({"forecast_period": 0.0}) == list(range(25))
    assert forecasts({"forecast_horizon": 0.0}) == []
    assert forecasts({}, sim_time=True) == []
    with pytest.raises(ValueError, match="forecast_horizon .* must be longer than forecast_period"):
        Controller({"forecast_horizon": 0.01, "forecast_period": 0.01})
