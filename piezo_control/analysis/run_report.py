"""The analysis of recorded runs: metrics per run, a Markdown table of them, and paper-style
figures (PNG). Metrics are taken after ``skip`` seconds (`piezo analyze`: the first reference
period); the figures plot every run in a column of its own."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from piezo_control.analysis.metrics import Metrics, rms, tracking_metrics, window
from piezo_control.analysis.simulation import Run

if TYPE_CHECKING:
    from matplotlib.figure import Figure

MICRO = 1e6


@dataclass(frozen=True)
class Analysed:
    """One run and its metrics, as the table and the figures take it.

    Parameters
    ----------
    label : str
        The run's name in the table and the figure.
    run : Run
        Its per-sample signals.
    metrics : Metrics or None
        After ``skip``; None for an open-loop run (no reference).
    late_share : float, optional
        Of the steps after ``skip``, the share whose held command is not the one sent
        (:func:`late_share`); NaN where the bag does not say.
    """

    label: str
    run: Run
    metrics: Metrics | None  # None for an open-loop run (no reference)
    # of the steps after ``skip``, those on which the plant held another command than the
    # controller sent for the sample before (it came late); NaN where the bag does not say
    late_share: float = math.nan


def analyse(label: str, run: Run, skip: float,
            voltage_limits: tuple[float, float] | None = None) -> Analysed:
    """The run's metrics after ``skip`` seconds.

    Parameters
    ----------
    label : str
        The run's name.
    run : Run
        Its signals.
    skip : float
        Time left out at the start [s].
    voltage_limits : (float, float) or None, optional
        The command's limits [V], for the saturated time.

    Returns
    -------
    Analysed
        Without metrics for an open-loop run.
    """
    if np.all(np.isnan(run.reference)):
        return Analysed(label, run, None)
    metrics = tracking_metrics(run.time, run.reference, run.displacement, run.command, skip,
                               None, voltage_limits)
    return Analysed(label, run, metrics, late_share(run, skip))


def late_share(run: Run, skip: float) -> float:
    """The share of the steps after ``skip`` s whose held command is not the one sent.

    Parameters
    ----------
    run : Run
        Its ``held`` is compared with its ``command``.
    skip : float
        Time left out at the start [s].

    Returns
    -------
    float
        In [0, 1]; NaN where the run does not say what was held.
    """
    if run.held is None:
        return math.nan
    known = window(run.time, skip) & np.isfinite(run.held)
    if not known.any():
        return math.nan
    return float(np.mean(run.held[known] != run.command[known]))


def markdown_table(rows: Sequence[Analysed]) -> str:
    """A Markdown table of the runs' metrics, one row each, in um, ms, V and %.

    Parameters
    ----------
    rows : sequence of Analysed
        The runs.

    Returns
    -------
    str
        The table's lines.
    """
    head = ("| run | window [s] | RMS error [um] | max error [um] | IAE [um s] | overshoot [%] "
            "| settling 2 % [ms] | steady-state [um] | RMS cmd [V] | peak cmd [V] "
            "| saturated [s] | late commands [%] |")
    lines = [head, "|" + "---|" * 12]
    for row in rows:
        m = row.metrics
        if m is None:
            lines.append(f"| {row.label} | open loop | | | | | | | {rms(row.run.command):.3f}"
                         f" | {np.max(np.abs(row.run.command)):.3f} | | |")
            continue
        lines.append(
            f"| {row.label} | {m.window_start:.3f}-{m.window_end:.3f} "
            f"| {m.rms_error * MICRO:.3f} | {m.max_error * MICRO:.3f} | {m.iae * MICRO:.3f} "
            f"| {fmt(100 * m.overshoot, 1)} | {fmt(1e3 * m.settling_time, 0)} "
            f"| {fmt(m.steady_state_error * MICRO, 3)} | {m.rms_command:.3f} "
            f"| {m.peak_command:.3f} | {fmt(m.saturated_time, 3)}"
            f" | {fmt(100 * row.late_share, 2)} |")
    return "\n".join(lines)


def fmt(value: float, digits: int) -> str:
    return "-" if value is None or math.isnan(value) else f"{value:.{digits}f}"


FIGURE_DPI = 110
COLUMN_WIDTH, FIGURE_HEIGHT = 4.2, 7.5  # [in] per run, and of the figure
# Fixed margins [in] instead of tight_layout, which is slow (it measures every tick label): room
# for the tick and axis labels at this font size, and below the top row of an open-loop column
# for its command axis.
LEFT, RIGHT, BOTTOM, TOP, TITLES = 0.8, 0.15, 0.55, 0.35, 0.35
COLUMN_GAP, ROW_GAP, LOOP_ROW_GAP = 0.85, 0.25, 0.55
TICKS = 5  # at most, per axis: each tick costs drawing time


def figure(rows: Sequence[Analysed], path: Path, title: str = "") -> Path:
    """Response over reference, error and control effort per run (one column each), or the
    displacement-versus-voltage loop for an open-loop run. Plotted signals are reduced to the
    pixel resolution (see envelope); the metrics are always taken from every sample.

    Parameters
    ----------
    rows : sequence of Analysed
        The runs, the closed loops' columns first.
    path : pathlib.Path
        The PNG written.
    title : str, optional
        Above the columns; '' for none.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from matplotlib.figure import Figure

    closed = [r for r in rows if r.metrics is not None]
    opened = [r for r in rows if r.metrics is None]
    columns = max(1, len(closed) + len(opened))
    fig = Figure(figsize=(COLUMN_WIDTH * columns, FIGURE_HEIGHT))
    axes = fig.subplots(3, columns, squeeze=False)
    _fixed_margins(fig, columns, bool(title), LOOP_ROW_GAP if opened else ROW_GAP)
    for ax in axes.flat:
        ax.locator_params(nbins=TICKS)
    pixels = int(COLUMN_WIDTH * FIGURE_DPI)
    for col, row in enumerate(closed):
        run, ax = row.run, axes[:, col]
        for shown in ax[1:]:
            shown.sharex(ax[0])  # one time axis, labelled at the bottom
        for inner in ax[:2]:
            inner.tick_params(labelbottom=False)
        ax[0].plot(*envelope(run.time, run.reference * MICRO, pixels), "k--", lw=1,
                   label="reference")
        ax[0].plot(*envelope(run.time, run.displacement * MICRO, pixels), "C0", lw=1,
                   label="displacement")
        ax[0].set_ylabel("displacement [um]")
        ax[0].legend(loc="best", fontsize=7)
        ax[1].plot(*envelope(run.time, (run.reference - run.displacement) * MICRO, pixels), "C3",
                   lw=1)
        ax[1].set_ylabel("error [um]")
        ax[2].plot(*envelope(run.time, run.command, pixels), "C2", lw=1)
        ax[2].set_ylabel("command [V]")
        ax[2].set_xlabel("time [s]")
        ax[0].set_title(row.label, fontsize=9, y=1.0)  # a fixed y spares placing it by the ticks
    for offset, row in enumerate(opened):
        col = len(closed) + offset
        ax = axes[:, col]
        ax[2].sharex(ax[1])
        ax[1].tick_params(labelbottom=False)
        ax[0].plot(row.run.command, row.run.displacement * MICRO, "C0", lw=1)
        ax[0].set_xlabel("command [V]")
        ax[0].set_ylabel("displacement [um]")
        ax[0].set_title(f"{row.label}: hysteresis loop", fontsize=9, y=1.0)
        ax[1].plot(*envelope(row.run.time, row.run.displacement * MICRO, pixels), "C0", lw=1)
        ax[1].set_ylabel("displacement [um]")
        ax[2].plot(*envelope(row.run.time, row.run.command, pixels), "C2", lw=1)
        ax[2].set_ylabel("command [V]")
        ax[2].set_xlabel("time [s]")
    if title:
        fig.suptitle(title)
    fig.savefig(path, dpi=FIGURE_DPI)
    return path


def _fixed_margins(fig: Figure, columns: int, titled: bool, row_gap: float) -> None:
    width, height = fig.get_size_inches()
    axes_width = (width - LEFT - RIGHT - (columns - 1) * COLUMN_GAP) / columns
    top = TOP + TITLES * titled
    axes_height = (height - BOTTOM - top - 2 * row_gap) / 3
    fig.subplots_adjust(left=LEFT / width, right=1 - RIGHT / width, bottom=BOTTOM / height,
                        top=1 - top / height, wspace=COLUMN_GAP / axes_width,
                        hspace=row_gap / axes_height)


def envelope(x: np.ndarray, y: np.ndarray, buckets: int) -> tuple[np.ndarray, np.ndarray]:
    """(x, y) reduced to the first, smallest and largest sample of each of ``buckets`` runs of
    consecutive samples, in sample order: drawn at most ``buckets`` pixels wide, the line covers
    the pixels all samples would. Short signals are returned as they are.

    Parameters
    ----------
    x, y : numpy.ndarray
        The signal's abscissae and values.
    buckets : int
        The width it is drawn at [pixels].

    Returns
    -------
    x, y : numpy.ndarray
        The samples kept, in order.
    """
    per_bucket = y.size // buckets
    if per_bucket < 4:
        return x, y
    whole = per_bucket * buckets
    blocks = y[:whole].reshape(buckets, per_bucket)
    starts = np.arange(0, whole, per_bucket)
    kept = np.concatenate([starts, starts + np.argmin(blocks, axis=1),
                           starts + np.argmax(blocks, axis=1), np.arange(whole, y.size)])
    kept = np.unique(np.append(kept, y.size - 1))
    return x[kept], y[kept]

