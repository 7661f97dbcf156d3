"""Core tests of the plant and reference generator runtimes (piezo_control.plant.runtime,
reference_runtime) and of the load schedule: every decision those nodes make, without ROS."""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.plant.config import PLANT_PARAMS, PlantConfig
from piezo_control.plant.load_schedule import (
    format_load_schedule,
    load_at,
    parse_load_schedule,
)
from piezo_control.plant.presets import PRESETS, PX300, perturbed
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.references.config import ReferenceConfig
from piezo_control.references.runtime import ReferenceRuntime
from piezo_control.references.waveforms import Waveform
from piezo_control.safety.diagnostics import OK, WARN

DT = 1e-3
STAMP = 1_000_000  # [ns] a period


# --------------------------------------------------------------------------------------------
# Load schedule
# --------------------------------------------------------------------------------------------

def test_load_schedule_text():
    assert parse_load_schedule("0.5:10 1.5:0") == [(0.5, 10.0), (1.5, 0.0)]
    assert parse_load_schedule("") == []
    steps = [(0.1, 1.0 / 3.0), (0.30000000000000004, -2.0)]
    assert parse_load_schedule(format_load_schedule(steps)) == steps  # every digit kept
    for bad in ("0.5", "a:1", "1:2 0.5:1", "nan:1", "1:inf"):
        with pytest.raises(ValueError, match="load_schedule"):
            parse_load_schedule(bad)


def test_the_plant_applies_each_load_at_the_sample_the_offline_loop_does():
    steps = [(0.003, 2.0), (0.0051, -1.0), (0.0051, 4.0), (0.009, 0.0)]
    plant = PlantRuntime.of({"load_schedule": format_load_schedule(steps), "load_force": 0.5})
    applied = []
    for k in range(12):
        plant.tick(k, k * DT, k * STAMP)
        applied.append(plant.stage.load_force)
    offline = [float(load_at(steps, k * DT)) for k in range(12)]
    # the same from the first step on; before it the plant holds its load_force parameter
    assert applied[3:] == offline[3:] == [2.0, 2.0, 2.0, 4.0, 4.0, 4.0, 0.0, 0.0, 0.0]
    assert applied[:3] == [0.5] * 3 and offline[:3] == [0.0] * 3


def test_a_live_load_force_acts_at_once_until_the_next_step():
    plant = PlantRuntime.of({"load_schedule": "0.005:3"})
    plant.tick(0, 0.0, 0)
    plant.configure({"load_force": -2.0})
    assert plant.stage.load_force == -2.0
    for k in range(1, 6):
        plant.tick(k, k * DT, k * STAMP)
    assert plant.stage.load_force == 3.0


def test_a_bad_set_changes_nothing_and_a_new_schedule_starts_at_the_restart():
    plant = PlantRuntime.of({"load_schedule": "0.002:1"})
    before = plant.config
    with pytest.raises(ValueError, match="load_schedule must be 'TIME:FORCE"):
        plant.configure({"load_force": 3.0, "load_schedule": "soon:1"})
    with pytest.raises(ValueError, match="rate is read-only"):
        plant.configure({"rate": 10.0})
    assert plant.config is before and plant.stage.load_force == 0.0
    plant.configure({"load_schedule": "0.001:7"})
    for k in range(3):
        plant.tick(k, k * DT, k * STAMP)
    assert plant.stage.load_force == 1.0  # the running episode keeps its schedule
    plant.restart()
    plant.tick(0, 0.0, 0)
    plant.tick(1, DT, STAMP)
    assert plant.stage.load_force == 7.0


# --------------------------------------------------------------------------------------------
# Stage and command input
# --------------------------------------------------------------------------------------------

def test_the_plant_ticks_as_the_offline_open_loop_steps():
    """Commands held over each period, loads at t_k, noise from the seed: the samples equal
    simulate()'s open loop to the bit."""
    steps = [(0.05, 3.0)]
    waveform = Waveform("sine", 2.0, 0.5, 7.0)
    run = simulate(Scenario(PX300.with_sensor_noise(0.005), None, waveform, 0.1,
                            load_steps=steps, seed=4))
    plant = PlantRuntime.of({"sensor_noise": 0.005, "seed": 4,
                             "load_schedule": format_load_schedule(steps)})
    measured = []
    for k in range(100):
        measured.append(plant.tick(k, k * DT, k * STAMP))
        plant.on_command(waveform.evaluate(k * DT).position, k * DT)
    assert np.array_equal(np.array(measured), run.displacement)


def test_command_watchdog_drops_the_stage_to_zero_volts():
    plant = PlantRuntime.of({"command_timeout": 0.01, "signal_chain": False})
    plant.tick(0, 0.0, 0)
    plant.on_command(100.0, 0.0)
    for k in range(1, 11):
        plant.on_command(100.0, k * DT)
        plant.tick(k, k * DT, k * STAMP)
    pushed = plant.stage.measure()
    assert pushed > 1e-5 and plant.report().level == OK
    for k in range(11, 200):  # the controller died: no more commands
        plant.tick(k, k * DT, k * STAMP)
    assert plant.input.watchdog.trips == 1 and plant.report().level == WARN
    assert abs(plant.stage.measure()) < 1e-3 * pushed  # 0 V: the stage returned
    report = plant.report().values
    assert report["command_timeouts"] == "1" and report["holding"] == "True"


def test_stale_steps_and_dropped_commands_are_counted():
    plant = PlantRuntime.of()
    plant.tick(0, 0.0, 0)
    plant.on_command(1.0, 0.0)
    plant.tick(1, DT, STAMP)  # fresh
    plant.tick(2, 2 * DT, 2 * STAMP)  # stale: no new command
    plant.on_command(math.nan, 2 * DT)
    plant.malformed_command()
    plant.tick(3, 3 * DT, 3 * STAMP)  # stale: the NaN never reached the stage
    assert plant.input.steps == 3 and plant.input.stale == 2 and plant.input.dropped == 2
    assert plant.input.value == 1.0
    assert plant.report().values["stale_share"] == f"{2 / 3:.6f}"
    assert not plant.fresh
    plant.on_command(2.0, 3 * DT)
    assert plant.fresh


def test_restart_is_a_new_episode_from_rest_with_the_current_seed():
    plant = PlantRuntime.of({"sensor_noise": 0.01, "seed": 1})
    first = [plant.tick(k, k * DT, k * STAMP) for k in range(5)]
    plant.on_command(3.0, 5 * DT)
    plant.tick(5, 5 * DT, 5 * STAMP)
    plant.restart()
    assert (plant.input.steps, plant.input.stale, plant.fresh) == (0, 0, False)
    assert [plant.tick(k, k * DT, k * STAMP) for k in range(5)] == first  # at rest, the same noise
    plant.configure({"seed": 2})
    plant.restart()
    assert [plant.tick(k, k * DT, k * STAMP) for k in range(5)] != first


def test_the_plant_configuration_builds_its_model():
    config = PlantConfig.of({"signal_chain": False, "rate": 500})
    assert config.model() == PX300.without_chain() and config.period == 0.002
    assert PlantConfig.of({"sensor_noise": 0.01}).model() == PX300.with_sensor_noise(0.01)
    assert PlantConfig.of({"lockstep_duration": 1.5, "rate": 200.0}).episode_samples == 300


def test_the_plant_takes_a_base_model_and_a_perturbation_and_refuses_a_bad_one():
    config = PlantConfig.of({"preset": "px300_bouc_wen", "perturbation": "mass+20 stiffness-20"})
    assert config.model() == perturbed(perturbed(PRESETS["px300_bouc_wen"], "mass", 20.0),
                                       "stiffness", -20.0)
    assert PlantConfig.of({"perturbation": ""}).model() is PX300
    assert "px300+mass+20" not in PLANT_PARAMS["preset"].choices
    for bad, reason in (("mass20", "not <quantity>"), ("friction+20", "unknown perturbation"),
                        ("gain-120", "gain > 0"), ("gain+10 gain+10", "twice")):
        with pytest.raises(ValueError, match=reason):
            PlantConfig.of({"perturbation": bad})


# --------------------------------------------------------------------------------------------
# Reference generator
# --------------------------------------------------------------------------------------------

def test_each_clock_tick_asks_for_the_references_not_sent_yet_ahead_of_it():
    refs = ReferenceRuntime(ReferenceConfig.of(), lookahead=20)
    ms = 1_000_000
    assert list(refs.on_clock(0)) == list(range(0, 21))
    assert list(refs.on_clock(10 * ms)) == list(range(21, 31))
    assert list(refs.on_clock(10 * ms)) == list(range(10, 31))  # again: answered again
    assert list(refs.on_clock(20 * ms)) == list(range(31, 41))
    assert list(refs.on_clock(0)) == list(range(0, 21))  # back: a new episode
    assert refs.stamp_ns(7) == 7 * ms


def test_in_real_time_each_tick_sends_the_references_up_to_the_preview_not_sent_yet():
    config = ReferenceConfig.of({"preview": 0.005})
    refs = ReferenceRuntime(config, lookahead=config.preview_samples)
    assert list(refs.due(0)) == list(range(0, 6))  # the first: all up to its preview
    assert list(refs.due(1)) == [6]
    assert list(refs.due(4)) == [7, 8, 9]  # after skipped ticks: the ones they would have sent
    assert ReferenceConfig.of({"preview": 0.0}).preview_samples == 0


def test_a_generator_that_wakes_less_often_still_sends_every_reference_ahead():
    config = ReferenceConfig.of({"preview": 0.01, "publish_period": 0.005})
    refs = ReferenceRuntime(config, lookahead=config.preview_samples)
    assert refs.wake(0) == (0, range(0, 11))
    sent = [list(refs.wake(tick)[1]) for tick in (1, 2)]
    assert sent == [list(range(11, 16)), list(range(16, 21))]  # each 5-10 ms before its instant
    # in whole references, never beyond the preview: a rate or preview set apart still works
    assert ReferenceConfig.of({"publish_period": 0.005, "rate": 250.0}).publish_samples == 1
    assert ReferenceConfig.of({"publish_period": 0.02, "preview": 0.01}).publish_samples == 10
    assert ReferenceConfig.of({"publish_period": 0.005, "preview": 0.0}).publish_samples == 1


def test_each_reference_is_the_waveform_at_its_sample_time():
    config = ReferenceConfig.of({"waveform": "square", "amplitude": 2e-5, "frequency": 5.0,
                                 "rate": 500.0})
    refs = ReferenceRuntime(config)
    for k in (0, 1, 57, 123):
        point, t_ns = refs.point(k)
        assert point == Waveform("square", 2e-5, 0.0, 5.0).evaluate(k * 0.002)
        assert t_ns == round(k * 0.002 * 1e9)


def test_the_references_a_clock_asks_for_are_their_points_and_follow_a_waveform_change():
    refs = ReferenceRuntime(ReferenceConfig.of({"waveform": "triangle", "rate": 3000.0}),
                            lookahead=20)
    ms = 1_000_000

    def expected(ks: range) -> list[tuple[int, float, float, float]]:
        return [(refs.stamp_ns(k), *refs.point(k)[0]) for k in ks]

    for clock_ns in (0, 10 * ms, 10 * ms, 990 * ms, 1000 * ms, 0):  # on, again, past AHEAD, back
        ks = refs.on_clock(clock_ns)
        assert refs.points(ks) == expected(ks)
    refs.configure({"amplitude": 3e-6})  # mid-episode: the next answer has the new waveform
    ks = refs.on_clock(10 * ms)
    assert refs.points(ks) == expected(ks) and refs.points(ks)[0][1] != 0.0


def test_a_change_of_frequency_keeps_the_phase_and_a_new_episode_starts_from_zero():
    refs = ReferenceRuntime(ReferenceConfig.of({"amplitude": 10e-6}), lookahead=5)  # 1 Hz sine
    crest = refs.point(250)[0]  # a quarter period in
    refs.configure({"frequency": 2.0})
    after = refs.point(251)[0]
    # From the crest on at 2 Hz: no jump (from t = 0.251 s at 2 Hz it would be about -0.1 um)
    assert crest.position == pytest.approx(10e-6)
    assert after.position == pytest.approx(10e-6 * math.cos(2 * math.pi * 2.0 * 1e-3), rel=1e-9)
    assert after.velocity < 0.0
    assert refs.point(251 + 500)[0].position == pytest.approx(after.position, rel=1e-9)
    refs.configure({"amplitude": 5e-6})  # not the frequency: the phase stays as it is
    assert refs.point(251)[0].position == pytest.approx(0.5 * after.position, rel=1e-9)
    # Under sim time a /clock back at 0 is a new episode: the waveform from t = 0 again
    refs.on_clock(5_000_000)
    ks = refs.on_clock(0)
    assert [list(point[1:]) for point in refs.points(ks)] == Waveform(
        "sine", 5e-6, 0.0, 2.0).samples(0, len(ks), 1e-3)


def test_a_waveform_change_no_waveform_takes_is_refused():
    refs = ReferenceRuntime(ReferenceConfig.of({"waveform": "square"}))
    before = refs.config
    with pytest.raises(ValueError, match="edge_time"):
        refs.configure({"frequency": 60.0})  # the 10 ms edges no longer fit half a period
    assert refs.config is before
    refs.configure({"frequency": 20.0, "amplitude": 1e-6})
    assert refs.config.wave == Waveform("square", 1e-6, 0.0, 20.0)


def test_the_band_waveforms_take_their_parameters_as_a_combination():
    refs = ReferenceRuntime(ReferenceConfig.of({"amplitude": 1e-6}))
    refs.configure({"waveform": "sweep"})  # the defaults make a sweep: 1..100 Hz over 10 s
    assert refs.config.wave == Waveform("sweep", 1e-6, 0.0, 1.0, 0.01, 100.0, 10.0)
    refs.configure({"waveform": "noise", "frequency": 2.0, "frequency_end": 200.0, "seed": 7})
    assert refs.point(321)[0] == Waveform("noise", 1e-6, 0.0, 2.0, 0.01, 200.0, 10.0,
                                          7).evaluate(0.321)
    before = refs.config
    for bad, reason in (({"frequency_end": 1.0}, "frequency < frequency_end"),
                        ({"waveform": "sweep", "sweep_time": 0.015}, "two edge_times"),
                        ({"frequency": 0.01}, "at most 2000 harmonics")):
        with pytest.raises(ValueError, match=reason):
            refs.configure(bad)
        assert refs.config is before
    # a sine reads none of them: the same wave whatever they are
    sine = ReferenceConfig.of({"frequency_end": 3.0, "sweep_time": 0.0, "seed": 9})
    assert sine.wave == Waveform("sine", sine.amplitude, 0.0, 1.0)


def test_the_plant_is_ready_to_step_on_a_fresh_command_or_once_none_is_coming():
    runtime = PlantRuntime.of({"command_timeout": 0.01})
    assert not runtime.ready_to_step  # nothing came yet
    runtime.on_command(1.0, 0.0)
    assert runtime.ready_to_step
    runtime.tick(1, 0.001, STAMP)
    assert not runtime.ready_to_step  # the command was taken: the next one is awaited
    # no command for longer than the timeout: 0 V, nothing to wait for
    runtime.tick(2, 0.02, 2 * STAMP)
    assert runtime.ready_to_step


def test_command_grace_must_leave_most_of_the_period():
    with pytest.raises(ValueError, match="command_grace must be below half the period"):
        PlantRuntime.of({"command_grace": 0.5e-3})
    assert PlantRuntime.of({"command_grace": 0.0}).config.command_grace == 0.0


def test_a_forecast_stamped_after_the_latest_sample_is_refused():
    plant = PlantRuntime.of({"preset": "px300"})
    plant.tick(0, 0.0, 0)
    forecast = (["stage"], [STAMP * (j + 1) for j in range(5)], [2.0] * 5)
    plant.on_forecast(10 * STAMP, lambda: forecast)  # no such sample yet: a rogue one
    plant.on_command(1.0, 0.0)  # sample 0's command, and its forecast
    plant.on_forecast(0, lambda: forecast)
    plant.tick(1, DT, STAMP)
    plant.tick(2, 2 * DT, 2 * STAMP)  # sample 1's command is late: sample 0's forecast has it
    assert plant.applied == 2.0 and plant.input.forecast.dropped == 1
    assert plant.report().values["forecast_steps"] == "1"
