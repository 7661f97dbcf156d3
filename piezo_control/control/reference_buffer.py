"""The references the controller has, by stamp (:class:`ReferenceBuffer`), and the joint's
reference in a trajectory message (:func:`joint_reference`)."""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Sequence

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.params.interface import STREAM_DEPTH
from piezo_control.references.waveforms import ReferencePoint, extrapolated, interpolated

# A reference older than this is held, not extrapolated further: its generator has stopped or
# stalled, and a square edge's jerk makes long extrapolations wrong.
MAX_EXTRAPOLATION = 0.002  # [s]

Point = tuple[float, float, float]  # xm [m], xm' [m/s], xm'' [m/s^2]

interpolated_compiled = compiled(interpolated)  # the same quintic, for points_ahead


class ReferenceBuffer:
    """References by stamp: sample t_k takes the reference of its instant.

    ``ready(t)`` once a reference stamped t or later is in; ``take(t)`` (sim time) gives the
    latest stamped at or before t with how far to advance it to t (0 in lockstep); ``at(t)``
    (real time) the point at t between the references around it. Both forget the older ones;
    ``ahead(t, ...)`` gives the points after t (a forecast's, eq. (P1)) and forgets none.
    References come in stamp order (one publisher), so a deque suffices; one stamped before the
    newest (a new publisher, or its clock set back) starts the buffer again.
    """

    def __init__(self, depth: int = STREAM_DEPTH) -> None:
        self._items: deque[tuple[int, Point]] = deque(maxlen=depth)
        self._newest_ns: float = -math.inf  # the stamp of the last one added
        points_ahead(np.zeros(1, np.int64), np.zeros((1, 3)), 0, 1, np.empty((1, 3)))  # compiled

    def add(self, stamp_ns: int, point: Point) -> None:
        if stamp_ns < self._newest_ns:
            self._items.clear()
        self._items.append((stamp_ns, point))
        self._newest_ns = stamp_ns

    def ready(self, stamp_ns: int) -> bool:
        return self._newest_ns >= stamp_ns

    def take(self, stamp_ns: int) -> tuple[Point, float]:
        """(the latest reference at or before ``stamp_ns`` [ns], the time from it to the stamp
        [s]); the older ones forgotten."""
        self._forget_before(stamp_ns)
        stamp, point = self._items[0]
        return point, max(stamp_ns - stamp, 0) * 1e-9

    def at(self, stamp_ns: int) -> Point | None:
        """The reference (xm [m], xm' [m/s], xm'' [m/s^2]) at ``stamp_ns`` [ns]: its own, or
        interpolated between the two around it; None unless references on both sides are in."""
        self._forget_before(stamp_ns)
        if not self._items or self._items[0][0] > stamp_ns:
            return None
        before_ns, before = self._items[0]
        if before_ns == stamp_ns:
            return before
        if len(self._items) < 2:
            return None
        after_ns, after = self._items[1]
        return tuple(interpolated(ReferencePoint(*before), ReferencePoint(*after),
                                  (after_ns - before_ns) * 1e-9, (stamp_ns - before_ns) * 1e-9))

    def ahead(self, stamp_ns: int, period_ns: int, out: np.ndarray) -> bool:
        """Into ``out[j]`` the reference at stamp_ns + (j + 1) period_ns [ns]
        (:func:`points_ahead`), forgetting none; False (``out`` untouched) with no reference at
        or before stamp_ns."""
        if not self._items or self._items[0][0] > stamp_ns:
            return False
        stamps = np.fromiter((stamp for stamp, _ in self._items), np.int64, len(self._items))
        points = np.array([point for _, point in self._items])
        points_ahead(stamps, points, stamp_ns, period_ns, out)
        return True

    def _forget_before(self, stamp_ns: int) -> None:
        """Drop the references before the latest one at or before ``stamp_ns``."""
        while len(self._items) > 1 and self._items[1][0] <= stamp_ns:
            self._items.popleft()


def joint_reference(names: Sequence[str], point: Sequence[Sequence[float]],
                    joint: str) -> Point | None:
    """The joint's reference in a trajectory point.

    Parameters
    ----------
    names : Sequence[str]
        The trajectory's joint names.
    point : Sequence[Sequence[float]]
        Its first point's (positions [m], velocities [m/s], accelerations [m/s^2]), or ()
        for no point; a velocity or acceleration left empty (positions only) is 0.
    joint : str
        The joint controlled.

    Returns
    -------
    Point or None
        xm [m], xm' [m/s], xm'' [m/s^2]; None without a finite reference for the joint.
    """
    if not point:
        return None
    if len(names) == 1 and names[0] == joint:  # what the reference generator sends
        index = 0
    elif joint in names:
        index = names.index(joint)
    else:
        return None
    positions, velocities, accelerations = point
    if len(positions) <= index:
        return None
    xm = float(positions[index])
    velocity = float(velocities[index]) if len(velocities) > index else 0.0
    acceleration = float(accelerations[index]) if len(accelerations) > index else 0.0
    if math.isfinite(xm) and math.isfinite(velocity) and math.isfinite(acceleration):
        return xm, velocity, acceleration
    return None


@compiled
def points_ahead(stamps_ns: np.ndarray, points: np.ndarray, start_ns: int, period_ns: int,
                 out: np.ndarray) -> None:
    """Into ``out[j]`` the reference at start_ns + (j + 1) period_ns from the references
    (``stamps_ns`` ascending, ``points`` their xm, xm', xm''): between two, on the quintic
    through both; past the newest, the newest advanced by at most MAX_EXTRAPOLATION."""
    i = 0
    n = stamps_ns.shape[0]
    for j in range(out.shape[0]):
        t = start_ns + (j + 1) * period_ns
        while i + 1 < n and stamps_ns[i + 1] <= t:
            i += 1
        a = ReferencePoint(points[i, 0], points[i, 1], points[i, 2])
        if i + 1 < n and stamps_ns[i] <= t:
            b = ReferencePoint(points[i + 1, 0], points[i + 1, 1], points[i + 1, 2])
            point = interpolated_compiled(a, b, (stamps_ns[i + 1] - stamps_ns[i]) * 1e-9,
                                          (t - stamps_ns[i]) * 1e-9)
        else:
            point = extrapolated(a, min(max(t - stamps_ns[i], 0) * 1e-9, MAX_EXTRAPOLATION))
        out[j, 0], out[j, 1], out[j, 2] = point
