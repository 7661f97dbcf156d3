"""The scan figures of docs/scanning.md: rasters, a spiral and a Lissajous figure on
``px300_xy`` with the demo's controller (config/px300_demo.yaml) on each axis, each after its
learning settled, with the coupling's compensation (eq. (D1), C identified one axis at a time)
and without."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.analysis.scan_figure import scan_figure
from piezo_control.analysis.scan_metrics import coupling_error, path_error, raster_errors
from piezo_control.analysis.scan_simulation import (
    ScanScenario,
    identify_coupling,
    simulate_scan,
    uncoupled,
)
from piezo_control.params.files import config_parameters
from piezo_control.plant.axes import PX300_XY
from piezo_control.references.scan import ScanPattern

NANO = 1e9
SIZE = 100e-6  # [m] the raster's span, the spiral's diameter
RASTERS = ((10.0, "<= 50 nm RMS each axis, coupling <= 25 nm"),
           (25.0, "<= 300 nm RMS each axis, coupling <= 25 nm"))
PATHS = (("spiral", 25), ("lissajous", 25))  # (kind, turns or x periods a frame) at 25 Hz
PATH_TARGET = "<= 0.3 % of 100 um RMS"


def raster_rows(rate: float, lines: int, frames: int, decoupling: np.ndarray, target: str,
                image: Path | None) -> list[dict[str, Any]]:
    """Two rows of a raster at ``rate``: compensated, each axis on its own."""
    controllers = [config_parameters("px300_demo.yaml", "controller")] * 2
    alone = ScanScenario(PX300_XY, controllers, ScanPattern("raster", SIZE, rate, lines), frames)
    reference = simulate_scan(uncoupled(alone))
    rows = []
    for name, scenario in (("inverse of C_hat (D1)", ScanScenario(
            PX300_XY, controllers, alone.pattern, frames, decoupling)), ("none", alone)):
        run = simulate_scan(scenario)
        x, y = raster_errors(run)
        rows.append({"scan": f"raster {rate:g} Hz, {lines} lines", "compensation": name,
                     "x_rms_nm": x.rms * NANO, "x_peak_nm": x.peak * NANO,
                     "y_rms_nm": y.rms * NANO, "y_peak_nm": y.peak * NANO,
                     "coupling_nm": coupling_error(run, reference) * NANO, "target": target})
        if image is not None and scenario.decoupling is not None:
            scan_figure(run, image, f"px300_xy, raster {rate:g} Hz, {lines} lines, frame"
                                    f" {frames}, compensated")
            image = None
    return rows


def path_row(kind: str, lines: int, frames: int, decoupling: np.ndarray) -> dict[str, Any]:
    """The row of a spiral or a Lissajous figure of 100 um at 25 Hz, compensated."""
    controllers = [config_parameters("px300_demo.yaml", "controller")] * 2
    pattern = ScanPattern(kind, SIZE, 25.0, lines)
    run = simulate_scan(ScanScenario(PX300_XY, controllers, pattern, frames, decoupling))
    error = path_error(run)
    return {"scan": f"{kind} 25 Hz, {lines} {'turns' if kind == 'spiral' else 'x periods'}",
            "compensation": "inverse of C_hat (D1)", "path_rms_nm": error * NANO,
            "path_percent": 100.0 * error / SIZE, "target": PATH_TARGET}


def scan_table(lines: int, frames: int, image: Path | None) -> list[dict[str, Any]]:
    """Every row of the scan table; the 10 Hz raster's last frame drawn into ``image``."""
    decoupling = np.linalg.inv(identify_coupling(PX300_XY))
    rows = []
    for rate, target in RASTERS:
        rows += raster_rows(rate, lines, frames, decoupling, target, image if rate == 10.0
                            else None)
    rows += [path_row(kind, turns, frames, decoupling) for kind, turns in PATHS]
    return rows
