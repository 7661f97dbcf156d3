"""Learning eq. (L1)-(L4), hysteresis feedforward eq. (H1)-(H2) and the notch eq. (N1), in the
offline core: convergence, memory reset, limits, bumpless switching, identification."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from piezo_control.analysis.identify import fit_hysteresis
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.control.config import ControllerConfig
from piezo_control.control.controller import Controller
from piezo_control.control.feedforward import PLAYS
from piezo_control.control.learning import (
    SATURATED_FORGETTING,
    LearningConfig,
    LearningState,
    inverse_mode_taps,
    learning_filter,
    learning_gains,
    learning_offset,
    learning_record,
    learning_start,
)
from piezo_control.control.notch import NotchConfig, notch_step
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.files import config_parameters
from piezo_control.params.interface import JOINT
from piezo_control.plant.presets import PX300
from piezo_control.plant.stage import Stage
from piezo_control.references.waveforms import Waveform

DT = 1e-3
SINE = Waveform("sine", 10e-6, 0.0, 1.0)
with open("config/px300_demo.yaml") as file:
    DEMO = yaml.safe_load(file)["/**/controller"]["ros__parameters"]
ADAPTIVE = {k: v for k, v in DEMO.items() if not k.startswith(("learning", "feedforward",
                                                                  "notch"))}
ADAPTIVE.update(mode="adaptive", k2=200.0, velocity_cutoff=400.0)


def period_errors(values: dict, waveform: Waveform = SINE, periods: int = 6) -> np.ndarray:
    """RMS error [m] of each whole period of an offline run on px300."""
    run = simulate(Scenario(PX300, values, waveform, periods / waveform.frequency))
    error = (run.reference - run.displacement).reshape(periods, -1)
    return np.sqrt(np.mean(error**2, axis=1))


def test_learning_converges_where_the_law_alone_does_not():
    without = period_errors(ADAPTIVE)
    learned = period_errors({**ADAPTIVE, "learning": "repetitive"})
    assert np.array_equal(learned[0], without[0])  # nothing is learned before a whole period
    assert learned[-1] < 0.25 * without[-1]
    assert np.all(np.diff(learned[1:]) < 0.0)  # falls period after period
    assert learned[-1] < 100e-9 < without[-1]


def mode_response(u: np.ndarray, frequency: float, damping: float) -> np.ndarray:
    """The periodic steady state of w^2 / (s^2 + 2 zeta w s + w^2) driven by ``u`` (one period
    sampled at DT)."""
    w, s = 2.0 * math.pi * frequency, 2j * math.pi * np.fft.rfftfreq(u.size, DT)
    return np.fft.irfft(np.fft.rfft(u) * w**2 / (s**2 + 2.0 * damping * w * s + w**2), u.size)


def test_the_learning_filter_inverts_the_mode_it_is_built_for():
    t = np.arange(1000) * DT
    u = sum(np.sin(2.0 * math.pi * f * t + f) for f in (1.0, 20.0, 45.0, 70.0))
    for frequency, damping in ((200.0, 0.18), (150.0, 0.05)):
        y = mode_response(u, frequency, damping)
        taps = inverse_mode_taps(frequency, damping, DT)
        inverted = np.array([learning_filter(taps, y, j) for j in range(t.size)])
        assert np.abs(y - u).max() > 0.05 * np.abs(u).max()  # the mode does change it
        assert np.abs(inverted - u).max() < 0.01 * np.abs(u).max()
    assert sum(taps) == pytest.approx(1.0)  # a constant error passes as it is
    assert inverse_mode_taps(0.0, 0.18, DT) == (0.0, 1.0, 0.0)  # 0 Hz: no filter


def test_the_best_controller_learns_the_square_below_its_target_the_filter_helping():
    square = Waveform("square", 25e-6, 25e-6, 1.0, 0.01)  # 0-50 um, 10 ms edges
    best = config_parameters("px300_demo.yaml", "controller")
    learned = period_errors(best, square, 13)
    unfiltered = period_errors({**best, "learning_filter_frequency": 0.0}, square, 13)
    alone = period_errors({**best, "learning": "none"}, square, 13)
    assert learned[-1] < 250e-9 < alone[-1]  # the square's target (experiments.beyond.TARGETS)
    assert learned[-1] < 0.25 * alone[-1]  # measured 72 against 512 nm
    # the learning filter's share: 64-72 against 78-154 nm over the last four periods
    assert learned[-4:].mean() < 0.75 * unfiltered[-4:].mean()


def test_the_adaptation_slows_only_while_a_period_is_learned():
    slow = {**ADAPTIVE, "learning_adaptation": 0.2}
    betas = ADAPTIVE["beta_0"], ADAPTIVE["beta_3"]
    learning = Controller({**slow, "learning": "repetitive"})
    learning.follow_reference(SINE)
    assert learning.gains.laws.adaptive.betas[0::3] == pytest.approx((0.2 * betas[0],
                                                                    0.2 * betas[1]))
    learning.follow_reference(Waveform("step", 10e-6, 0.0, 1.0))  # nothing to learn
    assert learning.gains.laws.adaptive.betas[0::3] == betas
    off = Controller(slow)
    off.follow_reference(SINE)
    assert off.gains.laws.adaptive.betas[0::3] == betas


def test_a_negative_learning_filter_frequency_is_refused():
    with pytest.raises(ValueError, match="learning_filter_frequency must be >= 0"):
        Controller({**ADAPTIVE, "learning_filter_frequency": -200.0})


def test_a_non_periodic_reference_is_not_learned():
    step = Waveform("step", 10e-6, 0.0, 1.0)
    runs = [simulate(Scenario(PX300, {**ADAPTIVE, "learning": learning}, step, 2.5))
            for learning in ("none", "repetitive")]
    assert np.array_equal(runs[0].command, runs[1].command)


def closed_loop(controller: Controller, stage: Stage, waveform: Waveform, start: int,
                samples: int) -> np.ndarray:
    """Commands of ``samples`` steps from sample ``start`` on a Python-stepped stage."""
    commands = np.empty(samples)
    for k in range(samples):
        point = waveform.evaluate((start + k) * DT)
        commands[k] = controller.step(tuple(point), stage.measure(), DT)
        stage.step(commands[k], DT)
    return commands


def learned_controller(**values) -> tuple[Controller, Stage]:
    controller = Controller({**ADAPTIVE, "learning": "repetitive", **values})
    controller.follow_reference(SINE)
    stage = Stage(PX300)
    closed_loop(controller, stage, SINE, 0, 3000)
    return controller, stage


def test_the_memory_resets_on_a_change_of_period_or_shape():
    controller, stage = learned_controller()
    assert np.abs(controller.memory[0]).max() > 1e-8  # something was learned
    for changed in (Waveform("sine", 10e-6, 0.0, 2.0), Waveform("sine", 20e-6, 0.0, 2.0),
                    Waveform("triangle", 20e-6, 0.0, 2.0)):
        controller.follow_reference(changed)
        closed_loop(controller, stage, changed, 3000, 1)
        assert not controller.memory[0].any() and controller.carried_state.learning.collected == 1.0
        assert controller.carried_state.learning.samples == 500.0
        closed_loop(controller, stage, changed, 3001, 1200)
        assert controller.memory[0].any()  # learning again
    controller.configure({"learning_period": 0.25})  # a fixed period overrides the reference's
    closed_loop(controller, stage, SINE, 4201, 1)
    assert controller.carried_state.learning.samples == 250.0 and not controller.memory[0].any()


def test_learning_switches_on_and_off_without_a_bump():
    controller, stage = learned_controller()
    gains = controller.gains.learning
    offsets, commands, start = [], [], 3000

    def run(samples: int) -> None:
        nonlocal start
        for _ in range(samples):
            commands.extend(closed_loop(controller, stage, SINE, start, 1))
            offsets.append(learning_offset(gains, controller.carried_state.learning,
                                           controller.memory))
            start += 1

    run(1000)
    steady = np.abs(np.diff(offsets)).max()  # how much c[n] moves from sample to sample
    steady_command = np.abs(np.diff(commands)).max()
    controller.configure({"learning": "none"})
    run(1200)
    assert offsets[1000] != 0.0 and offsets[-1] == 0.0  # faded out over one period
    controller.configure({"learning": "repetitive"})
    run(1200)
    assert offsets[-1] != 0.0  # faded in again
    assert np.abs(np.diff(offsets)).max() < 1.5 * steady
    assert np.abs(np.diff(commands)).max() < 1.5 * steady_command  # no jump at either switch


def test_the_output_limits_hold_with_every_layer_at_its_extreme():
    rng = np.random.default_rng(1)
    controller = Controller({
        **ADAPTIVE, "learning": "repetitive", "learning_bound": 1e-3, "learning_gain": 2.0,
        "learning_period": 0.01, "feedforward": "hysteresis", "feedforward_bias": 50.0,
        **{f"feedforward_weight_{i}": 1e7 * (-1) ** i for i in range(PLAYS)},
        "learning_filter_frequency": 20.0, "learning_filter_damping": 10.0,
        "notch_frequency": 170.0, "notch_quality": 0.5})
    commands = []
    for k in range(3000):
        point = (rng.normal(0.0, 1e-4), rng.normal(0.0, 0.1), rng.normal(0.0, 100.0))
        commands.append(controller.step(point, rng.normal(0.0, 1e-4), DT))
    # driven to both limits and never past them (NaN fails the comparison)
    assert all(-7.5 <= command <= 7.5 for command in commands)
    assert min(commands) == -7.5 and max(commands) == 7.5


def test_the_feedforward_sits_inside_the_law_clamp():
    """The PI integrator does not wind up while the feedforward holds the output at a limit."""
    controller = Controller({**DEMO, "mode": "pi", "feedforward": "hysteresis",
                             "feedforward_weight_0": 1e6})
    for _ in range(200):  # xm = 10 um: u_ff = 10 V, beyond the 7.5 V limit
        assert controller.step((10e-6, 0.0, 0.0), 9e-6, DT) == 7.5
    integrator = controller.carried_state.laws.pi.integrator
    assert controller.step((10e-6, 0.0, 0.0), 9e-6, DT) == 7.5
    assert controller.carried_state.laws.pi.integrator == integrator


def test_switching_the_feedforward_and_the_notch_keeps_the_output():
    controller, stage = learned_controller()
    last = controller.carried_state.command
    controller.configure({"feedforward": "hysteresis", "feedforward_weight_0": 2e5,
                          "feedforward_weight_1": -5e4})
    controller.configure({"notch_frequency": 170.0})
    first = closed_loop(controller, stage, SINE, 3000, 1)[0]
    assert abs(first - last) < 0.05


def test_the_notch_passes_dc_and_removes_its_frequency():
    c = NotchConfig(notch_frequency=170.0, notch_quality=2.0).coefficients(DT)
    state, out = (0.0, 0.0), []
    for k in range(3000):
        y, state = notch_step(c, state, 1.0 + math.sin(2 * math.pi * 170.0 * k * DT))
        out.append(y)
    tail = np.array(out[-1000:])
    assert abs(tail.mean() - 1.0) < 1e-3 and np.ptp(tail) < 1e-3
    assert NotchConfig().coefficients(DT) == (1.0, 0.0, 0.0, 0.0, 0.0)


def play_by_hand(x: np.ndarray, radius: float) -> list[float]:
    """Eq. (H2) from its definition, apart from the code under test: each output is
    max(x - r, min(x + r, the output before)), from 0."""
    out, previous = [], 0.0
    for value in x:
        previous = max(value - radius, min(value + radius, previous))
        out.append(previous)
    return out


def backlash_of_half_width(x: np.ndarray, radius: float) -> list[float]:
    """A wrong operator: the play of half the radius."""
    return play_by_hand(x, radius / 2.0)


def test_identification_recovers_play_weights_of_plays_made_by_hand():
    t = np.arange(8000) * DT
    x = np.where(t < 4.0, 40e-6, 15e-6) * np.sin(2 * math.pi * t)
    radius = 4.3e-6
    weights = np.array([1.4e5, -4e4, -1e4, -5e3, -1.2e4, -4e3, 3e3, -8e3])

    def command(operator) -> np.ndarray:
        plays = np.array([operator(x, i * radius) for i in range(PLAYS)]).T
        return 0.01 + plays @ weights

    u = command(play_by_hand)
    fitted = fit_hysteresis(x, u, radius, skip=1000)
    assert np.allclose(fitted.weights, weights, rtol=1e-6) and fitted.bias == pytest.approx(0.01)
    assert fitted.fit_rms < 1e-9
    assert np.allclose(fitted.command(x), u, rtol=0, atol=1e-9)
    assert ControllerConfig.of(fitted.parameters()).feedforward.weights == fitted.weights
    # plays of another operator are not those the fit's operator gives: it cannot recover them
    wrong = fit_hysteresis(x, command(backlash_of_half_width), radius, skip=1000)
    assert not np.allclose(wrong.weights, weights, rtol=0.01) and wrong.fit_rms > 1e-3
    with pytest.raises(ValueError, match="not monotone"):
        fit_hysteresis(x, -u, radius, skip=1000)


def test_the_runtime_takes_the_period_from_the_reference_generator():
    runtime = ControllerRuntime.of({**ADAPTIVE, "learning": "repetitive"}, sim_time=False,
                                   clock=lambda: 0.0, listening=lambda: True)
    assert runtime.law.gains.learning.samples == 0  # nothing known: nothing learned
    runtime.on_generator_parameters({"waveform": "sine", "amplitude": 1e-5, "offset": 0.0,
                                     "frequency": 2.0, "edge_time": 0.01})
    assert runtime.law.gains.learning.samples == 500
    runtime.on_generator_parameters({"waveform": "step"})
    assert runtime.law.gains.learning.samples == 0
    runtime.on_generator_parameters({"frequency": -1.0})  # refused by the generator too
    assert runtime.waveform is None and runtime.law.gains.learning.samples == 0


def test_the_layers_table_runs_each_layer_on_each_stage():
    """A stage of the table is its preset with its perturbation (the batch of a model family
    gives each run's own figure); test_core_tracking_tables.py holds the figures to the docs."""
    from piezo_control.experiments import beyond

    rows = beyond.table(["px300", "px300_pi:mass+20"], ["pi", "adaptive + learning"], duration=5.0)
    assert [(r["stage"], r["controller"]) for r in rows] == [
        ("px300", "pi"), ("px300", "adaptive + learning"),
        ("px300_pi mass+20", "pi"), ("px300_pi mass+20", "adaptive + learning")]
    reference, sine = next(iter(beyond.REFERENCES.items()))
    column = f"{reference} [nm]"
    assert rows[1][column] < 0.2 * rows[0][column]  # learned after 4 s: measured 0.13
    learned = {**DEMO, **beyond.layer_parameters("adaptive + learning")}
    for stage, perturbation, row in (("px300_pi", "mass+20", rows[3]), ("px300_pi", "", None)):
        alone = round(beyond.rms_error(stage, perturbation, learned, sine, 5.0) * 1e9, 1)
        if row is not None:
            assert row[column] == alone  # the perturbed stage's own run
        else:
            assert rows[3][column] != alone  # not the nominal stage's
    assert len(beyond.markdown(rows[:2])) == 5 and ("px300", "mass+20") in beyond.stages()


def test_a_gap_in_the_samples_keeps_the_learning_in_phase():
    runtime = ControllerRuntime.of({**ADAPTIVE, "learning": "repetitive"}, sim_time=False,
                                   clock=lambda: 0.0, listening=lambda: True)
    runtime.on_generator_parameters({"waveform": "sine", "amplitude": 1e-5, "offset": 0.0,
                                     "frequency": 1.0, "edge_time": 0.01})
    runtime.on_reference(0, [JOINT], ((0.0,), (0.0,), (0.0,)))
    for k in range(300):
        runtime.on_displacement(k * 1_000_000, [JOINT], [0.0])
    assert runtime.law.carried_state.learning.phase == pytest.approx(0.3, abs=2e-3)
    runtime.on_displacement(500_000_000, [JOINT], [0.0])  # 200 ms of samples lost
    learning = runtime.law.carried_state.learning
    assert learning.phase == pytest.approx(0.501, abs=2e-3) and learning.collected == 1.0


def test_behind_a_notch_at_the_mode_pi_takes_three_times_its_gains():
    from piezo_control.experiments.beyond import PI_NOTCH, layer_parameters, rms_error

    demo = config_parameters("px300_demo.yaml", "controller")
    pi, notched = ({**demo, **layer_parameters(layer)} for layer in ("pi", PI_NOTCH))
    raised = {**notched, "notch_frequency": 0.0}  # the same gains without the notch
    errors = [rms_error("px300", "", values, SINE, 3.0) for values in (pi, notched, raised)]
    assert notched["kp"] == 3.0 * pi["kp"] and notched["notch_frequency"] > 0.0
    assert errors[1] < 0.5 * errors[0]  # the raised gains track better
    assert errors[2] > 10.0 * errors[0]  # and without the notch the mode takes over


def test_an_error_at_the_output_limits_is_not_learned():
    """A period with a saturated sample updates nothing (a transient at the limits would be
    replayed every period); a whole period of unsaturated errors since does."""
    config = LearningConfig.of({"learning": "repetitive", "learning_cutoff": 400.0})
    gains = learning_gains(config, DT, 10 * DT, 1.0)
    memory = np.zeros((4, 10))
    state = learning_start(gains, LearningState(), memory)
    for k in range(15):  # sample 3 at the limits: the update at the period's end is skipped
        state = learning_record(gains, state, memory, 1e-6, DT, k == 3)
    assert not memory[0].any()
    for _ in range(10):
        state = learning_record(gains, state, memory, 1e-6, DT, False)
    assert memory[0].min() > 0.25e-6


def test_a_period_at_the_output_limits_halves_the_memory():
    """A correction that holds the output at a limit (learned before a load came) must unwind:
    each period that saturated scales c by SATURATED_FORGETTING, and a clean period learns
    again."""
    config = LearningConfig.of({"learning": "repetitive", "learning_cutoff": 400.0})
    gains = learning_gains(config, DT, 10 * DT, 1.0)
    memory = np.zeros((4, 10))
    state = learning_start(gains, LearningState(), memory)

    def one_period(error: float, saturated_sample: int = -1) -> LearningState:
        """Samples up to and including the next period's end (the phase wraps)."""
        nonlocal state
        for k in range(100):
            before = state.phase
            state = learning_record(gains, state, memory, error, DT, k == saturated_sample)
            if state.phase < before:
                return state
        raise AssertionError("no period's end")

    for _ in range(3):  # the first period ramps w to 1, the next learn
        one_period(1e-6)
    learned = memory[0].copy()
    assert state.weight == 1.0 and learned.min() > 0.1e-6
    one_period(0.0, saturated_sample=5)
    np.testing.assert_array_equal(memory[0], SATURATED_FORGETTING * learned)
    one_period(0.0)  # a clean period of zero error: learned, c kept (Q passes DC)
    np.testing.assert_allclose(memory[0], SATURATED_FORGETTING * learned, rtol=0.05)
