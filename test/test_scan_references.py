"""Scan patterns: exact derivatives, periodic in the frame, the raster's lines where the
metrics take them."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.references.scan import ScanPattern

PATTERNS = (ScanPattern("raster", 100e-6, 10.0, 10), ScanPattern("raster", 100e-6, 10.0, 10,
            retrace=True), ScanPattern("spiral", 100e-6, 25.0, 20),
            ScanPattern("lissajous", 100e-6, 25.0, 25))


@pytest.mark.parametrize("pattern", PATTERNS, ids=lambda p: f"{p.kind}-{p.retrace}")
def test_derivatives_are_exact_and_the_frame_repeats(pattern: ScanPattern) -> None:
    t, h = np.arange(0.0, pattern.frame_period, 3.7e-4), 1e-6
    point, later, earlier = pattern.points(t), pattern.points(t + h), pattern.points(t - h)
    velocity = (later[:, 0] - earlier[:, 0]) / (2.0 * h)
    acceleration = (later[:, 1] - earlier[:, 1]) / (2.0 * h)
    assert np.max(np.abs(velocity - point[:, 1])) < 1e-7 * np.max(np.abs(point[:, 1]))
    assert np.max(np.abs(acceleration - point[:, 2])) < 1e-4 * np.max(np.abs(point[:, 2]))
    np.testing.assert_allclose(pattern.points(t + 3.0 * pattern.frame_period), point,
                               rtol=0.0, atol=1e-12 * np.max(np.abs(point)))


def test_a_raster_traces_each_line_at_constant_speed_its_slow_axis_held() -> None:
    pattern = ScanPattern("raster", 100e-6, 10.0, 5)
    line = np.arange(0.0, 0.1, 1e-4)
    for i in range(5):
        x, y = pattern.points(i * 0.1 + line)
        trace = (line >= 0.005) & (line <= 0.045)  # the central 80 % of the trace
        speed = x[1, trace]
        assert np.ptp(speed) < 1e-9 and speed[0] > 0.0
        assert np.ptp(y[0, : line.size // 2]) == 0.0  # y holds over the trace
        assert y[0, 0] == pytest.approx(-50e-6 + i * 25e-6, abs=1e-15)
    assert x[0].min() == pytest.approx(-50e-6) and x[0].max() == pytest.approx(50e-6)


def test_a_spiral_goes_out_to_its_radius_and_back_to_the_centre() -> None:
    pattern = ScanPattern("spiral", 100e-6, 25.0, 20)
    x, y = pattern.points(np.arange(0.0, pattern.frame_period, 1e-4))
    radius = np.hypot(x[0], y[0])
    assert radius[0] == 0.0 and radius.max() == pytest.approx(50e-6, rel=1e-6)


@pytest.mark.parametrize(("changes", "message"), [
    ({"kind": "zigzag"}, "unknown scan 'zigzag'"), ({"lines": 1}, "at least 2 lines"),
    ({"rate": 0.0}, "rate"), ({"turnaround": 0.6}, "turnaround")])
def test_a_bad_pattern_is_refused(changes: dict, message: str) -> None:
    values = {"kind": "raster", "size": 100e-6, "rate": 10.0, "lines": 10, **changes}
    with pytest.raises(ValueError, match=message):
        ScanPattern(**values)


def test_a_raster_images_the_retrace_too_when_its_slow_axis_ramps() -> None:
    from piezo_control.analysis.scan_metrics import imaged, line_samples
    from piezo_control.analysis.scan_simulation import ScanRun

    lines, rate = 4, 10.0
    time = np.arange(2 * 400) * 1e-3  # two frames of 4 lines at 10 Hz
    runs = {retrace: ScanRun(time, *(np.zeros((2, time.size)),) * 4,
                             ScanPattern("raster", 100e-6, rate, lines, retrace=retrace),
                             ("x", "y")) for retrace in (False, True)}
    traces, both = imaged(runs[False]), imaged(runs[True])
    assert traces.sum() == 4 * 40  # the last frame's traces, 40 of 50 samples each
    at = line_samples(runs[True].pattern, time)
    assert both.sum() == 7 * 40 and not np.any(both & at.retrace & (at.line == lines - 1))
    assert np.all(time[both] >= 0.4)  # the last frame only
