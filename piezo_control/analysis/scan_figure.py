"""The picture of a scan's last frame: a raster's error of each axis as an image (lines x
pixels, :func:`~.scan_metrics.error_image`) beside the path traced; a spiral's or a
Lissajous' path beside its 2-D error over the frame. matplotlib is imported here only.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from piezo_control.analysis.run_report import FIGURE_DPI
from piezo_control.analysis.scan_metrics import error_image, last_frame
from piezo_control.analysis.scan_simulation import ScanRun

NANO, MICRO = 1e9, 1e6
PANEL = 4.0  # [in] a panel's side


def scan_figure(run: ScanRun, path: Path, title: str = "") -> Path:
    """Draw the last frame of ``run`` into the PNG ``path``; returns it.

    Parameters
    ----------
    run : ScanRun
        The scan.
    path : pathlib.Path
        The PNG written.
    title : str, optional
        Over the panels.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    raster = run.pattern.kind == "raster"
    fig = Figure(figsize=(PANEL * 3, PANEL + 0.6), layout="constrained")
    axes = fig.subplots(1, 3)
    frame = last_frame(run)
    if raster:
        for panel, axis in zip(axes[:2], range(2)):
            image = error_image(run, axis) * NANO
            limit = float(np.nanmax(np.abs(image))) or 1.0
            shown = panel.imshow(image, cmap="RdBu_r", vmin=-limit, vmax=limit, aspect="auto",
                                 origin="lower", interpolation="nearest")
            panel.set(title=f"{run.joints[axis]} error (trace lines)", xlabel="pixel",
                      ylabel="line")
            fig.colorbar(shown, ax=panel, label="nm")
    else:
        error = run.reference[:2, frame] - run.displacement[:2, frame]
        t = run.time[frame] - run.time[frame][0]
        axes[0].plot(t, np.hypot(*error) * NANO, lw=0.5)
        axes[0].set(title="2-D error |r - m|", xlabel="time in the frame [s]", ylabel="nm")
        axes[1].plot(t, error[0] * NANO, lw=0.5, label=run.joints[0])
        axes[1].plot(t, error[1] * NANO, lw=0.5, label=run.joints[1])
        axes[1].set(title="error of each axis", xlabel="time in the frame [s]", ylabel="nm")
        axes[1].legend(loc="upper right")
    axes[2].plot(run.displacement[0, frame] * MICRO, run.displacement[1, frame] * MICRO,
                 lw=0.4)
    axes[2].set(title="path traced (sensors)", xlabel=f"{run.joints[0]} [um]",
                ylabel=f"{run.joints[1]} [um]", aspect="equal")
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=FIGURE_DPI)
    return path
