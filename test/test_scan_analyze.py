"""`piezo analyze --scan` on bags of an XY loop: a scan written as the nodes publish it reads
back on its frame, whole or cut anywhere, with the offline metrics and the frame's picture."""

from __future__ import annotations

import json
from dataclasses import replace

import numpy as np

from piezo_control.analysis.scan_metrics import path_error, raster_errors
from piezo_control.analysis.scan_simulation import ScanScenario, simulate_scan
from piezo_control.bags.scan_runs import read_scan_run, write_scan_run
from piezo_control.cli import main as cli
from piezo_control.params.files import config_parameters
from piezo_control.plant.axes import PX300_XY
from piezo_control.references.scan import ScanPattern

DEMO = config_parameters("px300_demo.yaml", "controller")


def test_a_raster_bag_gives_the_offline_metrics_and_its_frame(tmp_path, capsys) -> None:
    run = simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), ScanPattern("raster", 100e-6, 25.0,
                                                                         4), 6))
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


def test_a_spiral_bag_gives_its_path_error(tmp_path) -> None:
    run = simulate_scan(ScanScenario(PX300_XY, (DEMO, DEMO), ScanPattern("spiral", 100e-6, 25.0,
                                                                         5), 3))
    back = read_scan_run(write_scan_run(run, tmp_path / "bag"), "spiral", 25.0, 5)
    assert abs(back.pattern.size - 100e-6) < 1e-9  # from the references' largest radius
    assert np.hypot(*back.pattern.centre) < 1e-12  # where they rest
    assert path_error(back) == path_error(run)
