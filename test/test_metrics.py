"""Metrics against values computed by hand on synthetic signals."""

import math

import numpy as np
import pytest

from piezo_control.analysis.metrics import (
    integral_abs,
    max_abs,
    recovery_time,
    rms,
    square_edges,
    tracking_metrics,
)

DT = 1e-3


def test_rms_max_iae_of_a_known_error():
    time = np.arange(1000) * DT
    error = np.where(np.arange(1000) % 2 == 0, 3.0, -4.0)  # alternating 3, -4
    assert rms(error) == pytest.approx(math.sqrt((9 + 16) / 2))
    assert max_abs(error) == 4.0
    # rectangle rule over 999 periods: 500 of |3| and 499 of |-4|, each 1 ms
    assert integral_abs(time, error) == pytest.approx((500 * 3 + 499 * 4) * DT)
    assert math.isnan(rms(np.zeros(0)))


def test_tracking_metrics_window_and_saturated_time():
    time = np.arange(2000) * DT
    reference = np.sin(2 * np.pi * time)
    displacement = reference - 0.5  # constant error 0.5 everywhere
    command = np.where(time < 1.5, 1.0, 10.0)  # at the upper limit from 1.5 s
    m = tracking_metrics(time, reference, displacement, command, start=1.0,
                         voltage_limits=(-10.0, 10.0))
    assert m.window_start == 1.0 and m.window_end == pytest.approx(1.999)
    assert m.rms_error == pytest.approx(0.5) and m.max_error == pytest.approx(0.5)
    assert m.iae == pytest.approx(0.5 * 0.999)
    # samples at 10 V from 1.5 s to 1.998 s, each counted for its period: 499 ms
    assert m.saturated_time == pytest.approx(0.499)
    assert m.rms_command == pytest.approx(math.sqrt((500 * 1 + 500 * 100) / 1000))
    assert m.edges == 0 and math.isnan(m.overshoot)


def first_order_square(tau: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A 0..1 square of period 2 s (edges at 1 s, 2 s) followed by x' = (r - x) / tau."""
    time = np.arange(4000) * DT
    reference = np.where((time % 2.0) >= 1.0, 1.0, 0.0)
    x = np.zeros_like(time)
    for k in range(1, time.size):
        x[k] = x[k - 1] + DT / tau * (reference[k - 1] - x[k - 1])
    return time, reference, x


def test_square_edges_of_a_first_order_response():
    tau = 0.05
    time, reference, x = first_order_square(tau)
    edges = square_edges(time, reference, x)
    assert [e.time for e in edges] == pytest.approx([1.0, 2.0, 3.0])
    assert [e.span for e in edges] == [1.0, -1.0, 1.0]
    for edge in edges:
        assert edge.overshoot == 0.0  # a first-order lag never overshoots
        # within 2 %: (1 - DT/tau)^n <= 0.02 -> n = ceil(ln 0.02 / ln(0.98)) = 194 samples; the
        # response at the crossing sample still holds the old level, so it settles one later
        n = math.ceil(math.log(0.02) / math.log(1 - DT / tau))
        assert edge.settling_time == pytest.approx(n * DT, abs=1.5 * DT)
        assert abs(edge.steady_state_error) < 1e-8


def test_overshoot_of_a_known_bump():
    time = np.arange(2000) * DT
    reference = np.where(time >= 1.0, 2.0, 0.0)
    displacement = reference.copy()
    displacement[(time >= 1.1) & (time < 1.2)] = 2.3  # 0.3 beyond a span of 2: 15 %
    (edge,) = square_edges(time, reference, displacement)
    assert edge.overshoot == pytest.approx(0.15)
    assert edge.settling_time == pytest.approx(0.2)  # back inside 2 % (0.04) at 1.2 s


def test_recovery_time():
    time = np.arange(1000) * DT
    error = np.where((time >= 0.3) & (time < 0.42), 5.0, 0.01)
    assert recovery_time(time, error, 0.3, 1.0, band=0.1) == pytest.approx(0.12)
    assert math.isnan(recovery_time(time, np.full(1000, 5.0), 0.3, 1.0, band=0.1))
    assert recovery_time(time, np.zeros(1000), 0.3, 1.0, band=0.1) == 0.0
