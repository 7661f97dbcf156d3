"""The reference the law tracks at each sample (:class:`LawReference`): the generator's, by
stamp; the stage's own position until the first comes; joined from the stage over
``start_ramp`` after a start, a resume or an open loop."""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from piezo_control.control.reference_buffer import MAX_EXTRAPOLATION, Point, ReferenceBuffer
from piezo_control.references.waveforms import ReferencePoint, approached, extrapolated


class LawReference:
    """The law's reference, sample by sample.

    Parameters
    ----------
    sim_time : bool
        Lockstep: each sample takes the reference of its own stamp, and nothing ramps (all
        starts at sim time 0, as the offline loop it equals).
    start_ramp : Callable[[], float]
        The configuration's ``start_ramp`` [s] now (it may be set while running).

    Attributes
    ----------
    references : ReferenceBuffer
        The generator's references by stamp.
    latest : Point or None
        The newest reference, or the held position; None before the first sample.
    """

    def __init__(self, sim_time: bool, start_ramp: Callable[[], float]) -> None:
        self.sim_time = sim_time
        self.start_ramp = start_ramp
        self.references = ReferenceBuffer()
        self.latest: Point | None = None
        self.latest_stamp_ns = 0
        self.held_target = False  # latest is the position the first sample found
        # start_ramp: the position the law's reference leaves from, and the ramp's first stamp
        self.ramp_origin: float | None = None
        self.ramp_start_ns: int | None = None
        # The ramp's compiled calls loaded now: numba loads each at its first call, 10-30 ms,
        # and at the law's first sample the controller would skip the samples meanwhile.
        if not sim_time:
            approached(0.0, extrapolated(ReferencePoint(0.0, 0.0, 0.0), 0.0), 0.0, 1.0)

    @property
    def ramping(self) -> bool:
        return self.ramp_origin is not None

    def add(self, stamp_ns: int, point: Point) -> None:
        """A reference of the generator; the first one after a held position is joined from it."""
        if self.held_target:
            self.held_target = False
            self.ramp_from(self.latest[0])
        self.latest, self.latest_stamp_ns = point, stamp_ns
        self.references.add(stamp_ns, point)

    def hold(self, position: float, stamp_ns: int) -> None:
        """No reference yet: a fixed target at ``position`` [m], so that the integrator and
        estimates cannot drift."""
        if self.latest is None:
            self.latest, self.latest_stamp_ns = (position, 0.0, 0.0), stamp_ns
            self.held_target = True

    def at(self, stamp_ns: int) -> tuple[Point, float]:
        """(the reference of the sample ``stamp_ns`` [ns], how far [s] the law advances it):
        sim time, the one of its stamp; real time, the two around it interpolated to it, or the
        latest advanced by at most MAX_EXTRAPOLATION."""
        if self.sim_time:
            return self.references.take(stamp_ns)
        if (reference := self.references.at(stamp_ns)) is not None:
            return reference, 0.0
        ahead = min(max((stamp_ns - self.latest_stamp_ns) * 1e-9, 0.0), MAX_EXTRAPOLATION)
        return self.latest, ahead

    def ramp_from(self, position: float) -> None:
        """Start the law's reference at ``position`` [m] at the next sample (real time only)."""
        if self.start_ramp() > 0.0 and not self.sim_time:
            self.ramp_origin, self.ramp_start_ns = position, None

    def ramped(self, stamp_ns: int, reference: Point, ahead: float) -> tuple[Point, float]:
        """The law's (reference, ahead) on the ramp, if one runs; the reference once over."""
        if self.ramp_origin is None:
            return reference, ahead
        if self.ramp_start_ns is None:
            self.ramp_start_ns = stamp_ns
        elapsed, duration = (stamp_ns - self.ramp_start_ns) * 1e-9, self.start_ramp()
        if elapsed >= duration:
            self.ramp_origin = None
            return reference, ahead
        target = extrapolated(ReferencePoint(*reference), ahead)
        return tuple(approached(self.ramp_origin, target, elapsed, duration)), 0.0

    def ahead(self, stamp_ns: int, period_ns: int, out: np.ndarray) -> None:
        """Into ``out[j]`` the reference at stamp_ns + (j + 1) period_ns [ns] (a forecast's,
        eq. (P1)); the latest held where no reference is at or before the stamp."""
        if not self.references.ahead(stamp_ns, period_ns, out):
            out[:] = (self.latest[0], 0.0, 0.0)
