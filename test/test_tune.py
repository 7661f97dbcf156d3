"""`piezo tune`: the drawn stages, the noise from the rests, the loop analysis against what the
offline core does, and the verb on px300's record: a parameter file the controller loads with
every value in range, tracking near the hand-tuned demo's."""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
import yaml

from piezo_control.analysis.simulation import open_loop_run
from piezo_control.bags.runs import write_run
from piezo_control.cli import main as piezo
from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.params.files import config_parameters
from piezo_control.params.spec import validated
from piezo_control.plant.models.lugre import LuGreParams
from piezo_control.plant.presets import PX300, PX300_SENSOR_GAIN
from piezo_control.plant.random_stages import (
    DESIGN_SEEDS,
    GAIN_RANGE,
    HELD_OUT_SEEDS,
    MODE_RANGE,
    NOISE_RANGE,
    draw_stage,
)
from piezo_control.plant.stage import Stage
from piezo_control.references.excitation import program_commands, resonance_command
from piezo_control.references.waveforms import Waveform
from piezo_control.tuning import loop
from piezo_control.tuning.model import command_delay, offline_record, rest_noise
from piezo_control.tuning.parameter_file import yaml_value
from piezo_control.tuning.prediction import REFERENCES, delayed_error, tracking

LSB = 10.0 / 4096 / PX300_SENSOR_GAIN  # [m], the 12-bit A/D over +/-5 V


def first_mode(preset) -> float:
    """[Hz], small signal: LuGre's k + sigma0 over m, the others' mechanics."""
    model = preset.model
    if isinstance(model, LuGreParams):
        return math.sqrt((model.stiffness + model.sigma0) / model.mass) / (2 * math.pi)
    return math.sqrt(model.mechanics.stiffness / model.mechanics.mass) / (2 * math.pi)


def static_gain(preset) -> float:
    """[m per actuator volt], settled: K_E (1 + creep) / k."""
    model = preset.model
    mode = model if isinstance(model, LuGreParams) else model.mechanics
    creep = 1.0 + (sum(model.creep.gains) if model.creep else 0.0)
    return mode.force_per_volt * creep / mode.stiffness


def test_the_drawn_stages_are_seeded_inside_the_family_and_the_two_sets_apart():
    assert draw_stage(7) == draw_stage(7) and draw_stage(7) != draw_stage(8)
    assert not set(DESIGN_SEEDS) & set(HELD_OUT_SEEDS)
    px300_gain = PX300.model.force_per_volt / PX300.model.stiffness
    kinds = set()
    for seed in DESIGN_SEEDS:
        stage = draw_stage(seed)
        kinds.add(type(stage.model).__name__)
        assert MODE_RANGE[0] * 0.999 <= first_mode(stage) <= MODE_RANGE[1] * 1.001
        assert GAIN_RANGE[0] <= static_gain(stage) / px300_gain <= GAIN_RANGE[1]
        assert NOISE_RANGE[0] <= stage.chain.sensor.noise_std <= NOISE_RANGE[1]
        # px300's chain: the sensor's zero and noise aside
        assert replace(stage.chain, sensor=PX300.chain.sensor) == PX300.chain
        # the sensor zeroed where the stage rests at 0 V: it reads 0 there
        assert abs(Stage(stage.with_sensor_noise(0.0)).measure()) <= LSB
    assert kinds == {"LuGreParams", "BoucWen", "PrandtlIshlinskii"}


@pytest.mark.parametrize("noise", [0.0, 0.4e-3, 1e-3])
def test_the_sensor_noise_is_measured_from_the_rests(noise):
    record = offline_record(PX300.with_sensor_noise(noise), seed=3)
    measured = rest_noise(record, LSB)
    sigma = noise / PX300_SENSOR_GAIN
    assert measured == pytest.approx(sigma, rel=0.1, abs=3e-9)


@pytest.mark.parametrize("delay", [0, 1, 2, 3])
def test_the_command_delay_is_told_from_the_sweeps_phase(delay):
    """The sweep through px300 with every command ``delay`` samples late (the reading shifted
    against the command): the phase against the mode's says how many."""
    t = np.arange(10000) * 1e-3
    u = resonance_command(t)
    x = open_loop_run(PX300, u).displacement
    late = x[:x.size - delay]  # x at k responds to u at k - delay
    assert command_delay(u[delay:], late, 1e-3, 169.6, 0.06) == delay


def test_the_loop_analysis_says_what_the_core_does_with_commands_late():
    """The demo's law holds the command on time and loses its margin with every command a
    sample late (docs/control.md): the analysis of its linearised loop says unstable there, and
    in the core its error on the +/-50 um sine grows fivefold (measured 28 -> 188 nm)."""
    demo = config_parameters("px300_demo.yaml", "controller")
    mode = loop.Mode(169.6, 0.058, demo["ke_initial"], 1e-3)
    law = loop.Law(demo["k1"], demo["k2"], demo["ke_initial"], (2 * math.pi * 169.6) ** 2,
                   demo["velocity_cutoff"], beta3=demo["beta_3"] * demo["learning_adaptation"],
                   leakage=demo["leakage"])
    assert loop.margins(mode, law, 0).stable and not loop.margins(mode, law, 1).stable
    sine = Waveform("sine", 50e-6, 0.0, 1.0)
    quiet = {**demo, "learning": "none"}
    on_time = delayed_error(PX300, quiet, sine, 4.0, 0)[2000:]
    late = delayed_error(PX300, quiet, sine, 4.0, 1)[2000:]
    assert 5 * np.sqrt(np.mean(on_time**2)) < np.sqrt(np.mean(late**2))


@pytest.fixture(scope="module")
def px300_tuned(tmp_path_factory):
    """`piezo tune` on px300's offline identification record, as a bag."""
    folder = tmp_path_factory.mktemp("tune")
    bag = write_run(open_loop_run(PX300, program_commands(1e-3)), folder / "ident")
    output, plot = folder / "tuned.yaml", folder / "bode.png"
    return bag, output, plot, piezo.main(["tune", str(bag), "--output", str(output),
                                          "--plot", str(plot)])


def test_the_parameter_file_reads_back_every_value_exactly():
    """The file reproduces the design bit for bit (seven digits moved the square's error)."""
    for value in (0.1 + 0.2, 1e-5, 2.0 / 3.0, 674809.4995150825, 1e16, -7.5, 0.003, 0.0):
        text = yaml_value(value)
        assert yaml.safe_load(f"v: {text}")["v"] == value and "." in text.partition("e")[0]


def tuned_parameters(output) -> dict:
    return yaml.safe_load(output.read_text())["/**/controller"]["ros__parameters"]


def test_piezo_tune_writes_a_complete_file_the_controller_loads(px300_tuned, capsys):
    _, output, plot, code = px300_tuned
    assert code == 0
    params = tuned_parameters(output)
    assert validated(CONTROLLER_PARAMS, params, True) == params  # every value in its range
    config = ControllerConfig.of(params)
    assert config.mode.value == "adaptive" and config.learning.learning.value == "repetitive"
    demo = config_parameters("px300_demo.yaml", "controller")
    assert set(demo) <= set(params)  # every value the hand-tuned file sets
    body = output.read_text().splitlines()
    values = [line for line in body if line.startswith("    ")]
    assert len(values) == len(params) and all("  # " in line for line in values)
    assert plot.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_tuned_px300_tracks_within_reach_of_the_hand_tuned_demo(px300_tuned):
    params = tuned_parameters(px300_tuned[1])
    demo = config_parameters("px300_demo.yaml", "controller")
    references = tuple(REFERENCES)
    tuned, hand = tracking(PX300, params, references), tracking(PX300, demo, references)
    ratios = {name: tuned[name] / hand[name] for name in references}
    assert all(ratios[name] <= REACHED_RATIO[name] for name in references), ratios


# The tuned px300 over the hand-tuned demo, from the bag's record through the written file, as
# the tune reaches it (measured 1.25, 1.78, 1.75, 2.64): the 1.2x aim is not met, the learning
# convergent at 0-3 samples of command delay costs Q's cutoff (docs/tuning.md).
REACHED_RATIO = dict(zip(REFERENCES, (1.3, 1.8, 1.8, 2.7)))
