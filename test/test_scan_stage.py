"""The stage of several axes: an uncoupled axis is the single-axis Stage bit for bit, the
coupling's static matrix is identified from one axis at a time, and its mode amplifies it."""

from __future__ import annotations

import numpy as np
import pytest

from piezo_control.analysis.scan_simulation import identify_coupling
from piezo_control.plant.axes import PX300_XY, MultiAxisStage, get_multi_axis_preset
from piezo_control.plant.coupling import Coupling
from piezo_control.plant.presets import PX300
from piezo_control.plant.stage import Stage


def test_an_uncoupled_axis_reads_what_the_single_axis_stage_reads() -> None:
    """Each axis: x is px300 itself, y px300 with its own mass and loop (docs/scanning.md)."""
    stage = MultiAxisStage(PX300_XY.uncoupled())
    singles = [Stage(PX300), Stage(PX300_XY.axes[1])]
    commands = 4.0 * np.sin(2.0 * np.pi * 7.0 * np.arange(400) * 1e-3)
    for u in commands:
        assert list(stage.measure()) == [single.measure() for single in singles]
        stage.step(np.array([u, -u]), 1e-3)
        for single, command in zip(singles, (u, -u)):
            single.step(command, 1e-3)
    assert list(stage.own_displacement) == [single.displacement for single in singles]
    assert singles[1].displacement != singles[0].displacement  # y is not x mirrored


def test_the_static_coupling_is_identified_one_axis_at_a_time() -> None:
    estimate = identify_coupling(PX300_XY)
    np.testing.assert_allclose(estimate, PX300_XY.coupling.array, atol=2e-4)
    assert estimate[1, 0] == pytest.approx(0.02, abs=1e-4)  # measured 0.02007


def amplitude(signal: np.ndarray, frequency: float, time: np.ndarray) -> float:
    """The amplitude of ``signal``'s component at ``frequency`` (a whole number of periods)."""
    phase = 2.0 * np.pi * frequency * time
    return float(np.hypot(signal @ np.sin(phase), signal @ np.cos(phase)) * 2.0 / time.size)


def parasitic_ratio(frequency: float) -> float:
    """y's parasitic motion over x's own at ``frequency`` [Hz], x under a sine, y at 0 V, over
    the second half second (the start's transient over)."""
    stage, samples = MultiAxisStage(PX300_XY), 1000
    own, seen = np.empty(samples), np.empty(samples)
    for k in range(samples):
        stage.step(np.array([0.5 * np.sin(2.0 * np.pi * frequency * k * 1e-3), 0.0]), 1e-3)
        own[k], seen[k] = stage.own_displacement[0], stage.displacement[1]
    later, time = slice(samples // 2, samples), np.arange(samples // 2) * 1e-3
    return amplitude(seen[later], frequency, time) / amplitude(own[later], frequency, time)


def test_the_coupled_mode_passes_the_static_coupling_below_it_and_amplifies_it_at_it() -> None:
    assert parasitic_ratio(4.0) == pytest.approx(0.02, rel=2e-3)
    # |H| of (C2), 1 / (2 zeta) = 10 at 300 Hz, 1.789 at 200 Hz, times sinc^2(f T) of x_j's
    # ramp between the samples: 0.7379 at 300 Hz, 0.8751 at 200 Hz
    assert parasitic_ratio(300.0) == pytest.approx(0.02 * 10.0 * 0.7379, rel=0.01)
    assert parasitic_ratio(200.0) == pytest.approx(0.02 * 1.789 * 0.8751, rel=0.01)


def test_a_coupling_must_be_square_with_a_unit_diagonal() -> None:
    with pytest.raises(ValueError, match="square"):
        Coupling(((1.0, 0.02),))
    with pytest.raises(ValueError, match="diagonal"):
        Coupling(((1.0, 0.02), (0.02, 0.9)))
    with pytest.raises(ValueError, match="unknown multi-axis preset 'xyz'; known: px300_xy"):
        get_multi_axis_preset("xyz")
