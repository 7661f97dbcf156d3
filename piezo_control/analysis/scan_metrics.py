"""Scan metrics: each axis's error on the central part of each raster line, the slow axis's
motion the fast one causes, a path's error; and the frame's error as an image (lines x
pixels).

The error is the reference less the sensor's reading (as the single-axis metrics,
:mod:`.metrics`); the coupling error is the slow axis's error every line shares, with the
coupling less without it (the same run on the uncoupled stage).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from piezo_control.analysis.scan_simulation import ScanRun
from piezo_control.references.scan import ScanPattern

CENTRAL = 0.8  # the share of each line the raster metrics take, about its middle
PIXELS = 100  # of a line in the frame's image, at most: at most a sample a pixel


@dataclass(frozen=True)
class LineSamples:
    """Where each sample of a raster falls: its line of the frame, whether it is on a retrace,
    and how far along the line's half it is (0 at the start of a trace or retrace, 1 at its end).
    """

    line: np.ndarray  # int
    retrace: np.ndarray  # bool
    along: np.ndarray  # in [0, 1)


def line_samples(pattern: ScanPattern, time: np.ndarray) -> LineSamples:
    """The line, direction and place along it of each sample at ``time`` [s] of a raster."""
    lines = time * pattern.rate + 1e-9  # a sample on a border (to rounding) falls after it
    half = (lines % 1.0) * 2.0
    return LineSamples((np.floor(lines).astype(int) % pattern.lines), half >= 1.0, half % 1.0)


def last_frame(run: ScanRun) -> np.ndarray:
    """The samples of the run's last whole frame (a boolean mask)."""
    frame, end = run.pattern.frame_period, run.time[-1] + (run.time[1] - run.time[0])
    start = (np.floor(end / frame + 1e-9) - 1.0) * frame
    return (run.time >= start - 1e-9) & (run.time < start + frame - 1e-9)


def imaged(run: ScanRun, central: float = CENTRAL) -> np.ndarray:
    """The last frame's samples a raster images: the central share of each trace, [(1 -
    central) / 2, (1 + central) / 2) of it (and of each retrace when the pattern images it, but
    the last, the slow axis's flyback)."""
    at = line_samples(run.pattern, run.time)
    middle = (at.along >= 0.5 * (1.0 - central)) & (at.along < 0.5 * (1.0 + central))
    direction = ~at.retrace
    if run.pattern.retrace:
        direction = ~at.retrace | (at.line < run.pattern.lines - 1)
    return last_frame(run) & middle & direction


@dataclass(frozen=True)
class AxisError:
    """One axis's error on the samples a metric takes [m]."""

    joint: str
    rms: float
    peak: float


def axis_errors(run: ScanRun, mask: np.ndarray) -> tuple[AxisError, ...]:
    """Each axis's RMS and peak error (reference - reading) on ``mask``'s samples."""
    errors = run.reference[:, mask] - run.displacement[:, mask]
    return tuple(AxisError(joint, float(np.sqrt(np.mean(e * e))), float(np.max(np.abs(e))))
                 for joint, e in zip(run.joints, errors))


def raster_errors(run: ScanRun, central: float = CENTRAL) -> tuple[AxisError, ...]:
    """Each axis's error on the central share of each line of the last frame."""
    return axis_errors(run, imaged(run, central))


def line_profile(run: ScanRun, axis: int, central: float = CENTRAL) -> np.ndarray:
    """The part of ``axis``'s error [m] every trace line of the last frame shares: the mean
    over the lines of each pixel of :func:`error_image`, less its mean over the line."""
    profile = np.mean(error_image(run, axis, central), axis=0)
    return profile - np.nanmean(profile)


def coupling_error(run: ScanRun, uncoupled: ScanRun, axis: int = 1,
                   central: float = CENTRAL) -> float:
    """The RMS [m] of the slow axis's (``axis``) motion the fast one causes: the line-
    synchronous error (:func:`line_profile`) of ``run`` less that of ``uncoupled`` (the same
    scenario without coupling or its compensation, scan_simulation.uncoupled), over the
    pixels. The mean over the lines leaves out what does not repeat line by line (the A/D's
    steps, the slow axis's noise), the difference the slow axis's own line-synchronous error
    (the settling of its step)."""
    difference = line_profile(run, axis, central) - line_profile(uncoupled, axis, central)
    return float(np.sqrt(np.mean(difference * difference)))


def path_error(run: ScanRun) -> float:
    """The RMS [m] of the 2-D error |r - m| over the last frame (a spiral's, a Lissajous')."""
    mask = last_frame(run)
    e = run.reference[:2, mask] - run.displacement[:2, mask]
    return float(np.sqrt(np.mean(np.sum(e * e, axis=0))))


def line_pixels(run: ScanRun, central: float = CENTRAL) -> int:
    """The pixels of a line's image: PIXELS, or fewer so that each holds a sample (a pixel
    wider than the samples' spacing)."""
    samples = central * 0.5 / run.pattern.rate / (run.time[1] - run.time[0])
    return int(min(PIXELS, np.ceil(samples) - 1))


def error_image(run: ScanRun, axis: int, central: float = CENTRAL) -> np.ndarray:
    """The last frame's error of ``axis`` [m] as an image: a row a trace line, a column a pixel
    of the line's central share (:func:`line_pixels`; the mean error of its samples)."""
    pixels = line_pixels(run, central)
    mask = imaged(run, central) & ~line_samples(run.pattern, run.time).retrace
    at = line_samples(run.pattern, run.time[mask])
    place = (at.along - 0.5 * (1.0 - central)) / central * pixels
    column = np.clip(place.astype(int), 0, pixels - 1)
    error = run.reference[axis, mask] - run.displacement[axis, mask]
    total, count = np.zeros((run.pattern.lines, pixels)), np.zeros((run.pattern.lines, pixels))
    np.add.at(total, (at.line, column), error)
    np.add.at(count, (at.line, column), 1.0)
    return total / count
