"""Frequency responses from records (piezo_control.analysis.frequency_response) against systems
whose response is known: a first-order discrete loop's bandwidth and peak sensitivity, a
second-order plant's resonance, the simulated Bouc-Wen stage's mode; and `piezo analyze
--frequency-response` on a bag."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import yaml
from scipy import signal

from piezo_control.analysis.frequency_response import (
    closed_loop_response,
    estimate,
    identify_resonance,
)
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.runs import write_run
from piezo_control.cli import analyze, identify
from piezo_control.control.controller import Controller
from piezo_control.control.notch import NotchConfig
from piezo_control.plant.presets import PRESETS
from piezo_control.references.waveforms import Waveform

PERIOD = 1e-3  # [s]


def samples(waveform: Waveform, duration: float) -> np.ndarray:
    return np.array([waveform.evaluate(k * PERIOD).position
                     for k in range(round(duration / PERIOD))])


def first_order_loop(a: float) -> tuple[list[float], list[float]]:
    """y[k+1] = y[k] + a (r[k] - y[k]): T(z) = a / (z - 1 + a)."""
    return [0.0, a], [1.0, a - 1.0]


@pytest.mark.parametrize("reference", [
    Waveform("multisine", 1.0, 0.0, 1.0, 0.01, 400.0),
    Waveform("noise", 1.0, 0.0, 1.0, 0.01, 400.0, seed=3),
    Waveform("sweep", 1.0, 0.0, 2.0, 0.05, 450.0, 10.0),
])
def test_a_first_order_loop_has_the_bandwidth_and_peak_sensitivity_of_its_transfer(reference):
    a = 0.3
    b, den = first_order_loop(a)
    r = samples(reference, 21.0)[1000:]  # past the fade-in
    y = signal.lfilter(b, den, r)
    loop = closed_loop_response(r, y, PERIOD)
    f = np.linspace(1.0, 400.0, 399001)
    _, t = signal.freqz(b, den, worN=f, fs=1.0 / PERIOD)
    exact_bandwidth = f[np.argmax(np.abs(t) < 1.0 / math.sqrt(2.0))]  # 57.4 Hz
    assert loop.bandwidth == pytest.approx(exact_bandwidth, rel=0.02)
    band = (f >= loop.sensitivity.frequency[0]) & (f <= loop.sensitivity.frequency[-1])
    exact_peak = 20.0 * np.log10(np.max(np.abs(1.0 - t[band])))
    assert loop.peak_sensitivity == pytest.approx(exact_peak, abs=0.1)
    assert np.min(loop.complementary.coherence) > 0.99  # linear and noise-free
    d = loop.as_dict()
    assert d["bandwidth_3db_hz"] == loop.bandwidth and d["band_high_hz"] <= 450.0


def test_an_oscillation_the_reference_does_not_drive_has_no_coherence():
    """A limit cycle at 150.37 Hz (not locked to the reference) on a linear loop: |S| peaks
    there, with gamma^2 near 0."""
    r = samples(Waveform("multisine", 1e-6, 0.0, 1.0, 0.01, 300.0), 21.0)[1000:]
    t = np.arange(r.size) * PERIOD
    y = signal.lfilter(*first_order_loop(0.3), r) + 2e-6 * np.sin(2 * np.pi * 150.37 * t)
    loop = closed_loop_response(r, y, PERIOD)
    assert loop.peak_frequency == pytest.approx(150.37, abs=1.0)
    assert loop.peak_coherence < 0.1 and loop.as_dict()["peak_coherence"] < 0.1
    assert np.median(loop.sensitivity.coherence) > 0.9


def test_no_crossing_in_the_band_is_no_bandwidth_and_a_constant_input_is_refused():
    r = samples(Waveform("multisine", 1.0, 0.0, 1.0, 0.01, 20.0), 11.0)[1000:]
    loop = closed_loop_response(r, signal.lfilter(*first_order_loop(0.9), r), PERIOD)
    assert math.isnan(loop.bandwidth) and loop.as_dict()["bandwidth_3db_hz"] is None
    with pytest.raises(ValueError, match="constant"):
        estimate(np.ones(5000), np.ones(5000), PERIOD)
    with pytest.raises(ValueError, match="non-finite"):
        estimate(np.full(5000, np.nan), np.ones(5000), PERIOD)


def test_a_second_order_plant_gives_its_resonance_and_damping():
    fn, zeta = 170.0, 0.05
    wn = 2.0 * math.pi * fn
    num, den, _ = signal.cont2discrete(([2e-6 * wn**2], [1.0, 2 * zeta * wn, wn**2]), PERIOD,
                                       method="zoh")
    u = samples(Waveform("sweep", 1.0, 0.0, 5.0, 0.05, 450.0, 20.0), 40.0)
    mode = identify_resonance(u, signal.lfilter(num.ravel(), den, u), PERIOD)
    assert mode.frequency == pytest.approx(fn, rel=0.01)
    assert mode.damping == pytest.approx(zeta, rel=0.05)
    assert mode.gain == pytest.approx(2e-6, rel=0.05)


def test_the_bouc_wen_stage_sweep_gives_its_mode():
    """The stage's one mode (piezo_control.plant.models.mechanics) is exact: 170 Hz, damping
    0.05."""
    preset = PRESETS["px300_bouc_wen"].without_chain()
    run = simulate(Scenario(preset, None, Waveform("sweep", 3.0, 0.0, 5.0, 0.05, 450.0, 20.0),
                            40.0))
    mode = identify_resonance(run.command, run.displacement, PERIOD)
    m = preset.model.mechanics
    assert mode.frequency == pytest.approx(math.sqrt(m.stiffness / m.mass) / (2.0 * math.pi),
                                           rel=0.01)
    assert mode.damping == pytest.approx(m.damping / (2.0 * math.sqrt(m.stiffness * m.mass)),
                                         rel=0.05)


def test_a_sweep_below_the_resonance_says_there_is_none_in_its_band():
    preset = PRESETS["px300_bouc_wen"].without_chain()
    run = simulate(Scenario(preset, None, Waveform("sweep", 3.0, 0.0, 2.0, 0.05, 60.0, 5.0),
                            10.0))
    with pytest.raises(ValueError, match="no resonance inside the excited band"):
        identify_resonance(run.command, run.displacement, PERIOD)


def test_analyze_writes_the_bode_plot_and_the_bandwidth_of_a_bag(tmp_path):
    pi = dict(mode="pi", kp=12501.0, ki=4.167e6, voltage_min=-7.5, voltage_max=7.5)
    reference = Waveform("multisine", 2e-6, 0.0, 1.0, 0.01, 300.0)
    run = simulate(Scenario(PRESETS["px300"], pi, reference, 6.0))
    bag = tmp_path / "multisine"
    write_run(run, bag)
    out = tmp_path / "analysis"
    assert analyze.main([str(bag), "--out", str(out), "--frequency-response"]) == 0
    assert (out / "bode.png").stat().st_size > 10_000
    response = json.loads((out / "metrics.json").read_text())["multisine"]["frequency_response"]
    offline = closed_loop_response(run.reference[1000:], run.displacement[1000:], PERIOD)
    assert response["bandwidth_3db_hz"] == pytest.approx(offline.bandwidth, rel=1e-6)
    assert "-3 dB bandwidth [Hz]" in (out / "metrics.md").read_text()
    open_loop = tmp_path / "open"
    write_run(simulate(Scenario(PRESETS["px300"], None, Waveform("sine", 1.0, 0.0, 1.0), 2.0)),
              open_loop)
    assert analyze.main([str(open_loop), "--out", str(tmp_path / "o"),
                         "--frequency-response"]) == 2


def test_identify_reports_the_resonance_of_an_open_loop_sweep_bag(tmp_path, capsys):
    preset = PRESETS["px300_bouc_wen"]
    run = simulate(Scenario(preset, None, Waveform("sweep", 0.3, 0.0, 5.0, 0.05, 450.0, 20.0),
                            40.0))
    write_run(run, tmp_path / "sweep")
    assert identify.main([str(tmp_path / "sweep"), "--output", str(tmp_path / "p.yaml"),
                          "--resonance"]) == 0
    out = capsys.readouterr().out
    mode = json.loads(out[out.index('{\n  "resonance"'):out.rindex("}") + 1])["resonance"]
    m = preset.model.mechanics
    assert mode["frequency"] == pytest.approx(math.sqrt(m.stiffness / m.mass) / (2 * math.pi),
                                              rel=0.02)
    written = yaml.safe_load((tmp_path / "p.yaml").read_text())["/**/controller"][
        "ros__parameters"]
    assert written["notch_frequency"] == pytest.approx(mode["frequency"])
    assert written["notch_quality"] == NotchConfig().notch_quality
    Controller(written)  # a file the controller takes as it is


def test_identify_writes_the_notch_quality_asked_and_refuses_one_out_of_range(tmp_path):
    run = simulate(Scenario(PRESETS["px300_bouc_wen"], None,
                            Waveform("sweep", 0.3, 0.0, 5.0, 0.05, 450.0, 20.0), 40.0))
    write_run(run, tmp_path / "sweep")
    common = [str(tmp_path / "sweep"), "--resonance", "--output"]
    assert identify.main([*common, str(tmp_path / "a.yaml"), "--notch-quality", "4"]) == 0
    written = yaml.safe_load((tmp_path / "a.yaml").read_text())["/**/controller"][
        "ros__parameters"]
    assert written["notch_quality"] == 4.0
    assert identify.main([*common, str(tmp_path / "b.yaml"), "--notch-quality", "0"]) == 2
    assert not (tmp_path / "b.yaml").exists()


def test_identify_without_resonance_writes_no_notch(tmp_path):
    run = simulate(Scenario(PRESETS["px300_bouc_wen"], None,
                            Waveform("sweep", 0.3, 0.0, 5.0, 0.05, 450.0, 20.0), 10.0))
    write_run(run, tmp_path / "sweep")
    assert identify.main([str(tmp_path / "sweep"), "--output", str(tmp_path / "p.yaml")]) == 0
    assert "notch_frequency" not in (tmp_path / "p.yaml").read_text()
