"""The offline scan on px300_xy with the demo's controller on each axis: the learning of the
frame, the compensation of the coupling (eq. (D1)), the metrics and the frame's picture.

Short frames (10 lines at 10 Hz, 1 s; a spiral of 10 turns at 25 Hz) keep it to seconds; the
bounds are the figures measured, rounded (docs/scanning.md has the 100-line frames)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from piezo_control.analysis.scan_figure import scan_figure
from piezo_control.analysis.scan_metrics import (
    coupling_error,
    error_image,
    imaged,
    path_error,
    raster_errors,
)
from piezo_control.analysis.scan_simulation import (
    ScanRun,
    ScanScenario,
    identify_coupling,
    simulate_scan,
    uncoupled,
)
from piezo_control.control.axes import MultiAxisController
from piezo_control.control.controller import Controller
from piezo_control.params.files import config_parameters
from piezo_control.plant.axes import PX300_XY
from piezo_control.references.scan import ScanPattern

DEMO = config_parameters("px300_demo.yaml", "controller")
RASTER = ScanPattern("raster", 100e-6, 10.0, 10)


@pytest.fixture(scope="module")
def rasters() -> dict[str, ScanRun]:
    decoupling = np.linalg.inv(identify_coupling(PX300_XY))
    alone = ScanScenario(PX300_XY, (DEMO, DEMO), RASTER, frames=12)
    return {"alone": simulate_scan(alone), "uncoupled": simulate_scan(uncoupled(alone)),
            "compensated": simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), RASTER, 12,
                                                      decoupling))}


def test_the_compensated_raster_meets_the_10_hz_figures(rasters: dict[str, ScanRun]) -> None:
    x, y = raster_errors(rasters["compensated"])
    assert x.rms < 31e-9 and x.peak < 145e-9  # measured 29.3 and 143.1 nm
    assert y.rms < 25e-9 and y.peak < 42e-9  # 23.5 and 40.6 nm
    assert coupling_error(rasters["compensated"], rasters["uncoupled"]) < 11e-9  # 10.1 nm


def test_the_compensation_halves_the_slow_axis_motion_the_fast_one_causes(
        rasters: dict[str, ScanRun]) -> None:
    alone, compensated = rasters["alone"], rasters["compensated"]
    assert coupling_error(alone, rasters["uncoupled"]) > 25e-9  # measured 26.5 nm
    assert raster_errors(alone)[1].rms > 50e-9  # 54.9 nm: 2.3 times the compensated
    assert (coupling_error(alone, rasters["uncoupled"])
            > 2.0 * coupling_error(compensated, rasters["uncoupled"]))


def test_the_image_is_the_traces_central_share_a_row_a_line(
        rasters: dict[str, ScanRun], tmp_path: Path) -> None:
    run = rasters["compensated"]
    image = error_image(run, 0)
    assert image.shape == (10, 39) and np.all(np.isfinite(image))  # 40 samples a trace
    trace = imaged(run)
    errors = run.reference[0, trace] - run.displacement[0, trace]
    assert np.min(image) >= np.min(errors) and np.max(image) <= np.max(errors)
    png = scan_figure(run, tmp_path / "frame.png", "raster")
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_the_spiral_learns_its_frame() -> None:
    decoupling = np.linalg.inv(identify_coupling(PX300_XY))
    spiral = ScanPattern("spiral", 100e-6, 25.0, 10)
    early = path_error(simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), spiral, 4, decoupling)))
    settled = path_error(simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), spiral, 12,
                                                    decoupling)))
    assert early > 550e-9 and settled < 85e-9  # measured 604 and 80.3 nm: 0.08 % of 100 um


def test_each_axis_steps_its_controller_on_the_decoupled_reference_and_reading() -> None:
    decoupling = np.array([[1.0, -0.01], [-0.02, 1.0]])
    both = MultiAxisController((DEMO, DEMO), decoupling)
    alone = [Controller(DEMO), Controller(DEMO)]
    references = np.array([[10e-6, 1e-3, 0.0], [-20e-6, 0.0, 0.0]])
    for measured in (np.array([1e-6, 2e-6]), np.array([3e-6, -1e-6])):
        own, readings = decoupling @ references, decoupling @ measured
        expected = [c.step(tuple(own[i]), float(readings[i]), 1e-3) for i, c in enumerate(alone)]
        assert list(both.step(references, measured, 1e-3)) == expected
