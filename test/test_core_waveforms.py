"""Core tests of the reference waveforms: derivatives against central finite differences
everywhere (edges are smoothed), levels and phases by hand, argument validation.

Finite-difference tolerances (h = 1e-7 s), from Taylor's theorem with the bounds
M3 >= sup|x'''|, M4 >= sup|x''''| (piecewise; on edges E''' max 60, E'''' max 360, E'' max 5.774):
- x is C^2 (x'' continuous), so |(x(t+h) - x(t-h))/2h - x'(t)| <= M3 h^2 / 6;
- v = x' is C^1 but v'' = x''' may jump (by <= 2 M3) at an edge's ends, so
  |(v(t+h) - v(t-h))/2h - v'(t)| <= M4 h^2 / 6 + M3 h / 2;
plus rounding: 64 eps (|offset| + |amplitude|) / h on positions, 64 eps max|v| / h on velocities,
and the error of t +/- h itself (eps t / h relative).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from piezo_control.references.waveforms import (
    ReferencePoint,
    Waveform,
    smoothstep,
    smoothstep_integral,
)

EPS = np.finfo(float).eps
H = 1e-7

CASES = [
    Waveform("sine", 50e-6, 0.0, 1.0),
    Waveform("sine", 10e-6, 3e-6, 7.3),
    Waveform("square", 25e-6, 25e-6, 0.5),
    Waveform("square", 5e-6, 5e-6, 1.0, edge_time=0.002),
    Waveform("square", 1.0, -0.5, 20.0, edge_time=0.01),
    Waveform("triangle", 50e-6, 0.0, 1.0),
    Waveform("triangle", 2.0, 1.0, 10.0, edge_time=0.03),
    Waveform("step", 25e-6, 25e-6, 0.0),
    Waveform("step", 1.0, 0.0, 0.0, edge_time=0.001),
    Waveform("constant", 3e-5, 1e-5, 0.0),
]


def bounds(w: Waveform) -> tuple[float, float, float]:
    """(M3, M4, max |v|) by hand."""
    a, tau = abs(w.amplitude), w.edge_time
    if w.kind == "sine":
        om = 2 * math.pi * w.frequency
        return a * om**3, a * om**4, a * om
    if w.kind in ("square", "step"):
        return 2 * a * 60 / tau**3, 2 * a * 360 / tau**4, 2 * a * 1.875 / tau
    if w.kind == "triangle":
        span = 0.5 / w.frequency - 0.3125 * tau  # raw rise, see test_triangle_levels
        scale = 2 * a / span
        return scale * 2 * 5.78 / tau**2, scale * 2 * 60 / tau**3, scale
    return 0.0, 0.0, 0.0


def sample_times(w: Waveform) -> np.ndarray:
    rng = np.random.default_rng(1234)
    span = 2.5 / w.frequency if w.frequency > 0 else 10 * w.edge_time
    times = list(rng.uniform(H, span, 3000))
    # densely around every edge / corner of the first periods
    if w.frequency > 0:
        period, tau = 1.0 / w.frequency, w.edge_time
        for k in range(5):
            times += list(k * 0.5 * period + np.linspace(-1.2 * tau, 1.2 * tau, 241))
    else:
        times += list(np.linspace(-0.2 * w.edge_time, 1.2 * w.edge_time, 401))
    return np.array([t for t in times if t > H])


@pytest.mark.parametrize("w", CASES, ids=lambda w: f"{w.kind}-{w.frequency}-{w.edge_time}")
def test_derivatives_match_central_differences(w):
    m3, m4, vmax = bounds(w)
    xmax = abs(w.offset) + abs(w.amplitude)
    for t in sample_times(w):
        t = float(t)
        p, lo, hi = w.evaluate(t), w.evaluate(t - H), w.evaluate(t + H)
        t_err = EPS * (abs(t) + H) / H
        tol_v = m3 * H**2 / 6 + 64 * EPS * xmax / H + t_err * vmax + 1e-300
        fd_v = (hi.position - lo.position) / (2 * H)
        assert abs(fd_v - p.velocity) <= tol_v, (t, fd_v, p.velocity, tol_v)
        tol_a = m4 * H**2 / 6 + m3 * H / 2 + 64 * EPS * vmax / H + t_err * abs(p.acceleration)
        fd_a = (hi.velocity - lo.velocity) / (2 * H)
        assert abs(fd_a - p.acceleration) <= tol_a + 1e-300, (t, fd_a, p.acceleration, tol_a)


def test_tolerances_are_tight_enough_to_mean_something():
    # the square edge's peak acceleration 5.77 * 2 A / tau^2 against its tolerance
    w = CASES[2]
    m3, m4, vmax = bounds(w)
    peak_a = 5.7735 * 2 * w.amplitude / w.edge_time**2
    assert m4 * H**2 / 6 + m3 * H / 2 + 64 * EPS * vmax / H < 1e-4 * peak_a
    assert m3 * H**2 / 6 + 64 * EPS * 50e-6 / H < 1e-6 * vmax


def test_smoothstep_by_hand():
    assert smoothstep(-1.0) == (0.0, 0.0, 0.0) and smoothstep(2.0) == (1.0, 0.0, 0.0)
    e, de, dde = smoothstep(0.5)
    assert e == 0.5 and de == pytest.approx(1.875) and dde == pytest.approx(0.0, abs=1e-15)
    s = 0.3  # 10 s^3 - 15 s^4 + 6 s^5 = 0.27 - 0.1215 + 0.01458
    assert smoothstep(s)[0] == pytest.approx(0.16308, rel=1e-12)
    assert smoothstep_integral(1.0) == pytest.approx(0.5) and smoothstep_integral(
        0.5
    ) == pytest.approx(0.078125)


@pytest.mark.parametrize("amp, off, f, tau", [(25e-6, 25e-6, 0.5, 0.01), (1.0, -2.0, 3.0, 0.05)])
def test_square_levels(amp, off, f, tau):
    w = Waveform("square", amp, off, f, edge_time=tau)
    period = 1.0 / f
    low, high = off - amp, off + amp
    assert w.evaluate(0.0).position == pytest.approx(low, abs=1e-15)  # starts low
    for t in (0.0, 0.25 * period, 0.5 * period - 1e-9):
        p = w.evaluate(t)
        assert p.position == pytest.approx(low, abs=1e-15) and p.velocity == 0.0
    for t in (0.5 * period + tau, 0.75 * period, period - 1e-9):
        p = w.evaluate(t)
        assert p.position == pytest.approx(high, abs=1e-12) and p.velocity == 0.0
    # mid-edge: halfway, at the peak speed 2 A * 1.875 / tau
    p = w.evaluate(0.5 * period + 0.5 * tau)
    assert p.position == pytest.approx(off, abs=1e-12 * (1 + abs(off)))
    assert p.velocity == pytest.approx(2 * amp * 1.875 / tau, rel=1e-9)
    # falls at the start of the second period, low again after the edge
    assert w.evaluate(period + 0.5 * tau).velocity == pytest.approx(
        -2 * amp * 1.875 / tau, rel=1e-9
    )
    assert w.evaluate(period + tau + 1e-9).position == pytest.approx(low, abs=1e-12)
    assert w.evaluate(1.25 * period).position == pytest.approx(low, abs=1e-12)


@pytest.mark.parametrize("amp, off, f, tau", [(50e-6, 0.0, 1.0, 0.01), (2.0, 1.0, 10.0, 0.03)])
def test_triangle_levels(amp, off, f, tau):
    w = Waveform("triangle", amp, off, f, edge_time=tau)
    period = 1.0 / f
    start = w.evaluate(0.0)
    assert start.position == pytest.approx(off - amp, abs=1e-12 * (abs(off) + amp))
    assert start.velocity == pytest.approx(0.0, abs=1e-12 * amp)  # at rest at the minimum
    top = w.evaluate(0.5 * period)
    assert top.position == pytest.approx(off + amp, abs=1e-12 * (abs(off) + amp))
    assert top.velocity == pytest.approx(0.0, abs=1e-9 * amp)
    # linear part: slope 2 A / (T/2 - 0.3125 tau); each corner loses
    # tau * 2 * (1/2 - (I(1) - I(1/2))) = 0.15625 tau of travel, two corners a half period
    slope = 2 * amp / (0.5 * period - 0.3125 * tau)
    mid = w.evaluate(0.25 * period)
    assert mid.position == pytest.approx(off, abs=1e-12 * (abs(off) + amp))
    assert mid.velocity == pytest.approx(slope, rel=1e-12)
    assert mid.acceleration == 0.0
    assert w.evaluate(0.75 * period).velocity == pytest.approx(-slope, rel=1e-12)
    assert w.evaluate(period).position == pytest.approx(off - amp, abs=1e-12 * (abs(off) + amp))


def test_sine_step_constant_by_hand():
    w = Waveform("sine", 50e-6, 1e-6, 2.0)
    t = 0.1
    om = 4 * math.pi
    p = w.evaluate(t)
    assert p.position == pytest.approx(1e-6 + 50e-6 * math.sin(om * t), rel=1e-14)
    assert p.velocity == pytest.approx(50e-6 * om * math.cos(om * t), rel=1e-14)
    assert p.acceleration == pytest.approx(-50e-6 * om**2 * math.sin(om * t), rel=1e-14)
    s = Waveform("step", 25e-6, 25e-6, 0.0, edge_time=0.01)
    assert s.evaluate(0.0).position == 0.0
    assert s.evaluate(0.02).position == pytest.approx(50e-6, rel=1e-14)
    assert s.evaluate(0.005).position == pytest.approx(25e-6, rel=1e-12)
    c = Waveform("constant", 9.0, 2e-6, 0.0)
    assert c.evaluate(3.7).position == 2e-6
    assert (c.evaluate(3.7).velocity, c.evaluate(3.7).acceleration) == (0.0, 0.0)


@pytest.mark.parametrize(
    "kwargs",
    [
        dict(kind="saw", amplitude=1.0, offset=0.0, frequency=1.0),
        dict(kind="sine", amplitude=math.nan, offset=0.0, frequency=1.0),
        dict(kind="sine", amplitude=1.0, offset=math.inf, frequency=1.0),
        dict(kind="sine", amplitude=1.0, offset=0.0, frequency=0.0),
        dict(kind="square", amplitude=1.0, offset=0.0, frequency=-1.0),
        dict(kind="triangle", amplitude=1.0, offset=0.0, frequency=math.nan),
        dict(kind="square", amplitude=1.0, offset=0.0, frequency=1.0, edge_time=0.0),
        dict(kind="step", amplitude=1.0, offset=0.0, frequency=0.0, edge_time=-0.01),
        dict(kind="square", amplitude=1.0, offset=0.0, frequency=50.0, edge_time=0.01),  # = T/2
        dict(kind="triangle", amplitude=1.0, offset=0.0, frequency=60.0, edge_time=0.01),
    ],
)
def test_invalid_arguments_raise(kwargs):
    with pytest.raises(ValueError):
        Waveform(**kwargs)


def test_reference_point_extrapolation_is_the_second_order_taylor_step():
    point = ReferencePoint(1.0, 2.0, 4.0).extrapolated(0.5)
    # x + v dt + a dt^2 / 2 = 1 + 1 + 0.5; v + a dt = 4; a unchanged
    assert (point.position, point.velocity, point.acceleration) == (2.5, 4.0, 4.0)
    assert ReferencePoint(1.0, 2.0, 4.0).extrapolated(0.0) == ReferencePoint(1.0, 2.0, 4.0)
    # on a sine, 4 ms ahead (the reference generator's period) is off by ~ A w^3 dt^3 / 6
    sine = Waveform("sine", 50e-6, 0.0, 1.0)
    ahead = sine.evaluate(0.3).extrapolated(4e-3)
    assert abs(ahead.position - sine.evaluate(0.304).position) < 50e-6 * (2 * math.pi) ** 3 * (
        4e-3) ** 3 / 6 * 1.01


BAND_CASES = [Waveform("sweep", 1e-5, 0.0, 1.0, frequency_end=100.0, sweep_time=2.0),
              Waveform("multisine", 1e-5, 0.0, 1.0, frequency_end=50.0),
              Waveform("noise", 1e-5, 0.0, 1.0, frequency_end=50.0, seed=3)]


@pytest.mark.parametrize("w", CASES + BAND_CASES, ids=lambda w: f"{w.kind}-{w.frequency}")
@pytest.mark.parametrize("period", [1e-3, 1.0 / 3000.0])
def test_samples_in_one_call_are_each_samples_evaluation_bit_for_bit(w, period):
    """What the reference generator sends ahead in lockstep equals its point by point values."""
    for start in (0, 123457):
        assert w.samples(start, start + 400, period) == [
            list(w.evaluate(k * period)) for k in range(start, start + 400)]
    assert w.samples(5, 5, period) == []
