"""Core tests of the frequency-response references (sweep, multisine, noise): derivatives
against central finite differences, the band they cover, periodicity, the seed, validation."""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.references.waveforms import Waveform

H = 1e-7

CASES = [
    Waveform("sweep", 10e-6, 0.0, 1.0, edge_time=0.05, frequency_end=200.0, sweep_time=5.0),
    Waveform("sweep", 2e-6, 1e-6, 5.0, edge_time=0.02, frequency_end=50.0, sweep_time=1.0),
    Waveform("multisine", 5e-6, 0.0, 1.0, edge_time=0.1, frequency_end=100.0),
    Waveform("noise", 5e-6, 2e-6, 2.0, edge_time=0.1, frequency_end=200.0, seed=7),
]


@pytest.mark.parametrize("w", CASES, ids=lambda w: w.kind)
def test_derivatives_match_finite_differences(w):
    """Central differences, h = 1e-7 s: the truncation M3 h^2 / 6 is below 1e-6 of the
    derivative's scale at these frequencies (M3 <= a (2 pi f1)^3, x smooth everywhere)."""
    times = np.random.default_rng(3).uniform(H, 3.0, 400)
    f1 = 2.0 * math.pi * w.frequency_end
    for t in times:
        p, before, after = w.evaluate(t), w.evaluate(t - H), w.evaluate(t + H)
        velocity = (after.position - before.position) / (2 * H)
        acceleration = (after.velocity - before.velocity) / (2 * H)
        scale_v = abs(w.amplitude) * f1 * 1.5 + 1e-300
        assert p.velocity == pytest.approx(velocity, abs=1e-5 * scale_v)
        assert p.acceleration == pytest.approx(acceleration, abs=1e-5 * scale_v * f1)


@pytest.mark.parametrize("w", CASES, ids=lambda w: w.kind)
def test_peak_and_start(w):
    """Starts at rest at the offset (faded in) and peaks at the amplitude (to 0.5 %)."""
    start = w.evaluate(0.0)
    assert start == (w.offset, 0.0, 0.0)
    span = w.sweep_time if w.kind == "sweep" else 1.0 / w.frequency
    x = np.array([w.evaluate(t).position for t in np.linspace(0, span, 40001)[1:]])
    assert np.max(np.abs(x - w.offset)) == pytest.approx(abs(w.amplitude), rel=0.005)


def test_sweep_instantaneous_frequency_runs_f0_to_f1():
    """Zero crossings of (W1): the local frequency is f0 exp(t / L), L = T / ln(f1 / f0)."""
    w = Waveform("sweep", 1.0, 0.0, 2.0, edge_time=0.05, frequency_end=100.0, sweep_time=4.0)
    t = np.arange(0.0, 4.0, 1e-5)
    x = np.array([w.evaluate(s).position for s in t])
    crossings = t[1:][np.signbit(x[1:]) != np.signbit(x[:-1])]
    crossings = crossings[(crossings > 0.3) & (crossings < 3.7)]
    local = 0.5 / np.diff(crossings)
    expected = 2.0 * np.exp(0.5 * (crossings[1:] + crossings[:-1]) / (4.0 / math.log(50.0)))
    assert np.max(np.abs(local / expected - 1.0)) < 0.01
    # repeated every sweep_time, at rest between
    assert w.evaluate(4.0 + 0.123) == pytest.approx(w.evaluate(0.123), abs=1e-9)
    assert w.evaluate(4.0) == (0.0, 0.0, 0.0)


@pytest.mark.parametrize("kind", ["multisine", "noise"])
def test_harmonics_fill_the_band_and_nothing_else(kind):
    """A DFT of one whole period after the fade: equal lines at every k f0 in [f0, f1], none
    outside (periodic in 1 / f0)."""
    w = Waveform(kind, 1.0, 0.0, 1.0, edge_time=0.1, frequency_end=50.0, seed=11)
    n = 1000
    x = np.array([w.evaluate(1.0 + k / n).position for k in range(n)])
    assert np.allclose(x, [w.evaluate(2.0 + k / n).position for k in range(n)], atol=1e-9)
    lines = np.abs(np.fft.rfft(x)) / n
    assert np.allclose(lines[1:51], lines[1], rtol=1e-6)
    assert np.max(lines[51:]) < 1e-9 * lines[1] and lines[0] < 1e-9 * lines[1]


def test_noise_is_deterministic_from_its_seed():
    def noise(seed: int) -> list[float]:
        w = Waveform("noise", 1.0, 0.0, 1.0, frequency_end=20.0, seed=seed)
        return [w.evaluate(0.5 + 0.01 * k).position for k in range(50)]

    assert noise(3) == noise(3)
    assert noise(3) != noise(4)
    # Schroeder's phases: a multisine does not depend on the seed
    one, other = (Waveform("multisine", 1.0, 0.0, 1.0, frequency_end=20.0, seed=seed)
                  for seed in (0, 9))
    assert [one.evaluate(0.5 + 0.01 * k) for k in range(50)] == [
        other.evaluate(0.5 + 0.01 * k) for k in range(50)]


@pytest.mark.parametrize("arguments, message", [
    (dict(kind="sweep", frequency=10.0, frequency_end=5.0, sweep_time=2.0), "frequency_end"),
    (dict(kind="sweep", frequency=1.0, frequency_end=5.0, sweep_time=0.01), "sweep_time"),
    (dict(kind="noise", frequency=0.0, frequency_end=5.0), "frequency"),
    (dict(kind="multisine", frequency=0.01, frequency_end=100.0), "harmonics"),
    (dict(kind="noise", frequency=1.0, frequency_end=5.0, seed=-2), "seed"),
    (dict(kind="noise", frequency=1.0, frequency_end=5.0, edge_time=0.0), "edge_time"),
])
def test_bad_bands_are_refused(arguments, message):
    with pytest.raises(ValueError, match=message):
        Waveform(amplitude=1e-6, offset=0.0, **arguments)
