"""`piezo analyze --scan` on bags of an XY loop: a scan written as the nodes publish it reads
back on its frame, whole or cut anywhere, with the offline metrics and the frame's picture; a
bag of two scans, the second switched to live, gives each its own span."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np
import pytest

from piezo_control.analysis.scan_metrics import path_error, raster_errors
from piezo_control.analysis.scan_simulation import (
    APPROACH_TIME,
    ScanRun,
    ScanScenario,
    simulate_scan,
)
from piezo_control.bags.scan_runs import read_scan_run, write_scan_run
from piezo_control.cli import main as cli
from piezo_control.params.files import config_parameters
from piezo_control.plant.axes import PX300_XY
from piezo_control.references.scan import ScanPattern

DEMO = config_parameters("px300_demo.yaml", "controller")
APPROACH = round(APPROACH_TIME / 1e-3)  # [samples] of a run's approach to its scan from rest


@pytest.fixture(scope="module")
def raster() -> ScanRun:
    return simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), ScanPattern("raster", 100e-6, 25.0,
                                                                          4), 6))


@pytest.fixture(scope="module")
def spiral() -> ScanRun:
    return simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), ScanPattern("spiral", 100e-6, 25.0,
                                                                          5), 3))


def test_a_raster_bag_gives_the_offline_metrics_and_its_frame(raster, tmp_path, capsys) -> None:
    run = raster
    cut = 137  # a bag that starts inside a frame, its time from its first sample
    late = replace(run, time=run.time[cut:] - run.time[cut], reference=run.reference[:, cut:],
                   displacement=run.displacement[:, cut:], position=run.position[:, cut:],
                   command=run.command[:, cut:])
    bags = [write_scan_run(run, tmp_path / "whole"), write_scan_run(late, tmp_path / "cut")]
    back = read_scan_run(bags[1], "raster", 25.0, 4)
    frame = run.pattern.frame_period  # the bag's start on the frame again, a frame earlier
    assert back.pattern == run.pattern and abs(back.time[0] - (run.time[cut] - frame)) < 1e-12
    np.testing.assert_array_equal(back.command[:, :-1], run.command[:, cut:-1])
    assert cli.main(["analyze", "--scan", "raster", "--scan-rate", "25", "--scan-lines", "4",
                     *map(str, bags), "--out", str(tmp_path / "out")]) == 0
    assert "x_rms_nm" in capsys.readouterr().out
    metrics = json.loads((tmp_path / "out" / "scan.json").read_text())
    x, y = raster_errors(run)
    for name in ("whole", "cut"):  # the last frame, the same samples in both
        assert metrics[name] == {"x_rms_nm": x.rms * 1e9, "x_peak_nm": x.peak * 1e9,
                                 "y_rms_nm": y.rms * 1e9, "y_peak_nm": y.peak * 1e9}
        assert (tmp_path / "out" / f"scan_{name}.png").read_bytes()[:4] == b"\x89PNG"


def test_a_spiral_bag_gives_its_path_error(spiral, tmp_path) -> None:
    run = spiral
    back = read_scan_run(write_scan_run(run, tmp_path / "bag"), "spiral", 25.0, 5)
    assert abs(back.pattern.size - 100e-6) < 1e-9  # from the references' largest radius
    assert np.hypot(*back.pattern.centre) < 1e-12  # where they rest
    assert path_error(back) == path_error(run)


def test_a_bag_of_a_raster_then_a_spiral_gives_each_its_own_span(raster, spiral,
                                                                 tmp_path) -> None:
    # the spiral switched to live after the raster's frames (the last frame of the bag is the
    # spiral's), the spiral after a raster in another
    bags = [write_scan_run(raster, tmp_path / "raster_spiral", followed_by=[spiral]),
            write_scan_run(spiral, tmp_path / "spiral_raster", followed_by=[raster])]
    for bag in bags:  # each scan's samples but the first of its approach from rest, the last
        # of which may be within SPAN_TOLERANCE of the pattern: those of the next one's too
        for run, kind, lines, metric in ((raster, "raster", 4, raster_errors),
                                         (spiral, "spiral", 5, path_error)):
            back = read_scan_run(bag, kind, 25.0, lines)
            first = int(np.argmin(np.sum(np.abs(run.reference - back.reference[:, :1]), axis=0)))
            own = run.time.size - first
            assert back.pattern == run.pattern and first < APPROACH
            assert own <= back.time.size < own + APPROACH
            np.testing.assert_array_equal(back.reference[:, :own], run.reference[:, first:])
            np.testing.assert_array_equal(back.displacement[:, :own], run.displacement[:, first:])
            assert metric(back) == metric(run)  # the last whole frame: the scan's own
