"""Scan patterns of two axes (x fast, y slow), each axis's xm, xm', xm'' exact, periodic in
the frame so that the learning (eq. (L1)-(L5)) learns a whole frame.

- ``raster``: x a triangle of span ``size`` at ``rate`` lines a second (each line a trace
  and a retrace), its turnarounds smoothed over ``turnaround`` of each half line (the
  triangle's quintic corners, :func:`~.waveforms.periodic.triangle`), so the central
  1 - turnaround of each trace is at constant speed; y over ``lines`` lines of the frame:
  without ``retrace`` it steps one pitch, size / (lines - 1), during each retrace (a quintic
  smoothstep) and flies back during the last one; with ``retrace`` (both directions imaged) it
  ramps over the frame but its last retrace, which flies back (a quintic joining the ramp's
  velocity at both ends);
- ``spiral``: x + i y = r(t) exp(i 2 pi rate t), r = (size / 2) (1 - cos(2 pi t / T)) / 2:
  ``lines`` turns a frame, out from the centre and back in;
- ``lissajous``: x = (size / 2) sin(2 pi rate t), y = (size / 2) sin(2 pi rate (lines - 1) /
  lines t): one frame of ``lines`` x periods.

The frame lasts T = lines / rate [s] in each.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.references.waveforms.edges import smoothstep
from piezo_control.references.waveforms.periodic import triangle

SCANS = ("raster", "spiral", "lissajous")
RASTER, SPIRAL, LISSAJOUS = range(3)


class ScanShape(NamedTuple):
    """A scan as the compiled functions read it (see :class:`ScanPattern`)."""

    kind: int  # index into SCANS
    size: float  # [m]
    rate: float  # [Hz]
    lines: int
    turnaround: float  # of a half line
    retrace: bool
    centre_x: float  # [m]
    centre_y: float  # [m]


@dataclass(frozen=True)
class ScanPattern:
    """A two-axis scan, checked; ``points(t)`` gives both axes' references.

    Parameters
    ----------
    kind : str
        One of SCANS.
    size : float
        The raster's and Lissajous' span per axis, the spiral's diameter [m].
    rate : float
        Lines a second (raster), turns a second (spiral), x's frequency (Lissajous) [Hz].
    lines : int
        Lines (raster), turns (spiral) or x periods (Lissajous) a frame, >= 2.
    turnaround : float, optional
        The raster's smoothed share of each half line, in (0, 0.5]; 0.2 by default.
    retrace : bool, optional
        The raster images the retrace too (y ramps); False: y steps during each retrace.
    centre : tuple of float, optional
        The pattern's centre (x, y) [m].
    """

    kind: str
    size: float
    rate: float
    lines: int
    turnaround: float = 0.2
    retrace: bool = False
    centre: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        if self.kind not in SCANS:
            raise ValueError(f"unknown scan {self.kind!r}; known: {', '.join(SCANS)}")
        if not (self.size > 0.0 and math.isfinite(self.size)):
            raise ValueError(f"a scan's size must be finite and > 0 m, got {self.size}")
        if not (self.rate > 0.0 and math.isfinite(self.rate)):
            raise ValueError(f"a scan's rate must be finite and > 0 Hz, got {self.rate}")
        if int(self.lines) != self.lines or self.lines < 2:
            raise ValueError(f"a scan needs at least 2 lines a frame, got {self.lines}")
        if not 0.0 < self.turnaround <= 0.5:
            raise ValueError(f"turnaround must be in (0, 0.5], got {self.turnaround}")

    @property
    def shape(self) -> ScanShape:
        """The pattern as the compiled functions read it."""
        return ScanShape(SCANS.index(self.kind), float(self.size), float(self.rate),
                         int(self.lines), float(self.turnaround), bool(self.retrace),
                         float(self.centre[0]), float(self.centre[1]))

    @property
    def frame_period(self) -> float:
        """T [s], one frame: lines / rate."""
        return self.lines / self.rate

    def points(self, times: np.ndarray) -> np.ndarray:
        """Both axes' references at ``times`` [s]: (2, 3, len(times)), [axis][xm, xm', xm'']."""
        times = np.asarray(times, dtype=float)
        out = np.empty((2, 3, times.size))
        scan_points(self.shape, times, out)
        return out


@compiled
def quintic(p0: float, v0: float, p1: float, v1: float, h: float,
            t: float) -> tuple[float, float, float]:
    """The quintic from (p0, v0, 0) to (p1, v1, 0) over h [s], at t in [0, h]."""
    gap, slope = p1 - p0 - h * v0, h * (v1 - v0)
    c3 = (20.0 * gap - 8.0 * slope) / (2.0 * h**3)
    c4 = (-30.0 * gap + 14.0 * slope) / (2.0 * h**4)
    c5 = (12.0 * gap - 6.0 * slope) / (2.0 * h**5)
    return (p0 + t * (v0 + t * t * (c3 + t * (c4 + t * c5))),
            v0 + t * t * (3.0 * c3 + t * (4.0 * c4 + t * 5.0 * c5)),
            t * (6.0 * c3 + t * (12.0 * c4 + t * 20.0 * c5)))


@compiled
def raster_slow(s: ScanShape, t: float) -> tuple[float, float, float]:
    """The raster's y (xm, xm', xm'') at t [s], from -size / 2 (see the module)."""
    a, line_time = 0.5 * s.size, 1.0 / s.rate
    frame = s.lines * line_time
    phase = t % frame
    line = min(int(phase / line_time), s.lines - 1)
    half = 0.5 * line_time
    into_retrace = phase - line * line_time - half
    if s.retrace:
        ramp_time = frame - half
        speed = s.size / ramp_time
        if phase < ramp_time:
            return -a + speed * phase, speed, 0.0
        return quintic(a, speed, -a, speed, half, phase - ramp_time)
    pitch = s.size / (s.lines - 1)
    start = -a + line * pitch
    if into_retrace <= 0.0:
        return start, 0.0, 0.0
    jump = pitch if line < s.lines - 1 else -s.size  # the last retrace flies back
    e, de, dde = smoothstep(into_retrace / half)
    return start + jump * e, jump * de / half, jump * dde / half**2


@compiled
def scan_point(s: ScanShape, t: float) -> tuple[float, float, float, float, float, float]:
    """(x, x', x'', y, y', y'') of the scan at t [s]: [m], [m/s], [m/s^2]."""
    a = 0.5 * s.size
    if s.kind == RASTER:
        shape, rate, curve = triangle(s.rate, s.turnaround * 0.5 / s.rate, t)
        y, vy, ay = raster_slow(s, t)
        x, vx, ax = a * shape, a * rate, a * curve
    elif s.kind == SPIRAL:
        w, big_w = 2.0 * math.pi * s.rate, 2.0 * math.pi * s.rate / s.lines
        r = 0.5 * a * (1.0 - math.cos(big_w * t))
        dr, ddr = 0.5 * a * big_w * math.sin(big_w * t), 0.5 * a * big_w**2 * math.cos(big_w * t)
        c, sn = math.cos(w * t), math.sin(w * t)
        x, vx = r * c, dr * c - r * w * sn
        ax = ddr * c - 2.0 * dr * w * sn - r * w * w * c
        y, vy = r * sn, dr * sn + r * w * c
        ay = ddr * sn + 2.0 * dr * w * c - r * w * w * sn
    else:
        wx = 2.0 * math.pi * s.rate
        wy = wx * (s.lines - 1) / s.lines
        x, vx, ax = a * math.sin(wx * t), a * wx * math.cos(wx * t), -a * wx * wx * math.sin(wx * t)
        y, vy, ay = a * math.sin(wy * t), a * wy * math.cos(wy * t), -a * wy * wy * math.sin(wy * t)
    return s.centre_x + x, vx, ax, s.centre_y + y, vy, ay


@compiled
def scan_points(s: ScanShape, times: np.ndarray, out: np.ndarray) -> None:
    """:func:`scan_point` at each of ``times`` into ``out`` (2, 3, len(times))."""
    for k in range(times.size):
        p = scan_point(s, times[k])
        for j in range(3):
            out[0, j, k] = p[j]
            out[1, j, k] = p[3 + j]
