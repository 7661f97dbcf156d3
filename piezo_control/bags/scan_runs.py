"""Scans as rosbag2 bags and back: an offline scan is written as the nodes' XY loop publishes
it (displacement naming both joints, a position and an effort each; reference points naming
both), and a bag of such a loop is read back as a ScanRun on its pattern's frame.

A bag does not say the pattern's kind, rate or lines (the generator's parameters): the reader
is told them, takes the size and centre from the references, finds where a frame starts by
fitting the pattern to the references (:func:`frame_offset`), and keeps the span of the bag
whose references are the pattern's (:func:`matched_span`): a bag may hold another scan too, one
switched to live, and the samples before the first reference.
"""

from __future__ import annotations

import math
import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from piezo_control.analysis.scan_simulation import ScanRun
from piezo_control.bags import cdr
from piezo_control.bags.reader import load_run, read_bag
from piezo_control.bags.writer import BagWriter
from piezo_control.params.interface import DISPLACEMENT, REFERENCE, TOPIC_TYPES
from piezo_control.references.scan import ScanPattern

FITTED = 400  # references the frame's start is fitted on
SPAN_TOLERANCE = 0.1  # of the size: a reference farther from the pattern is another scan's


def write_scan_run(run: ScanRun, path: str | os.PathLike[str], namespace: str = "/",
                   followed_by: Sequence[ScanRun] = ()) -> Path:
    """Write ``run`` as a bag of its joints, times its sample instants from 0 (sim time):
    displacement (each effort the command held over the step that ended at the sample) and
    reference, as the nodes' XY loop publishes them; then each of ``followed_by`` from the
    sample after the last one's, as scans switched live.

    Parameters
    ----------
    run : ScanRun
        The scan.
    path : str or os.PathLike
        The bag directory, new or empty.
    namespace : str, optional
        The topics' namespace; ``/`` by default.
    followed_by : sequence of ScanRun, optional
        Scans of the same joints after it; none by default.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    prefix = namespace.rstrip("/") + "/"
    joints = list(run.joints)
    samples = cdr.JointStateWriter(joints, frame_id=joints[0], efforts=len(joints))
    references = cdr.TrajectoryPointWriter(joints)
    start = 0.0  # [s] the instant of a scan's first sample
    with BagWriter(path) as bag:
        for topic in (DISPLACEMENT, REFERENCE):
            bag.add_topic(prefix + topic, TOPIC_TYPES[topic])
        for scan in (run, *followed_by):
            points = scan.pattern.points(scan.time)  # xm', xm'' beside the run's xm
            held = np.concatenate([np.zeros((len(joints), 1)), scan.command[:, :-1]], axis=1)
            stamps = np.round((start + scan.time - scan.time[0]) * 1e9).astype(np.int64)
            for k, ns in enumerate(stamps.tolist()):
                bag.write(prefix + DISPLACEMENT, samples.pack(
                    ns, scan.displacement[:, k].tolist(), held[:, k].tolist()), ns)
                bag.write(prefix + REFERENCE, references.pack(
                    ns, scan.reference[:, k].tolist(), points[:, 1, k].tolist(),
                    points[:, 2, k].tolist(), ns), ns)
            start += scan.time[-1] - scan.time[0] + (scan.time[1] - scan.time[0])
    return Path(path)


def frame_offset(pattern: ScanPattern, time: np.ndarray, reference: np.ndarray,
                 period: float, tolerance: float = math.inf) -> float:
    """The time [s] of a frame's start: the shift, in whole samples of ``period`` within one
    frame, that puts the pattern nearest ``reference`` (2, samples) at ``time`` [s] (least
    squares on FITTED of them, spread over the run, each square at most ``tolerance`` [m]
    squared: a reference of another scan weighs the same at every shift)."""
    chosen = np.linspace(0, time.size - 1, min(FITTED, time.size)).astype(int)
    shifts = np.arange(int(round(pattern.frame_period / period))) * period
    t, r = time[chosen], reference[:, chosen]
    cost = [float(np.sum(np.minimum((pattern.points(t - shift)[:, 0] - r) ** 2, tolerance**2)))
            for shift in shifts]
    return float(shifts[int(np.argmin(cost))])


def matched_span(pattern: ScanPattern, time: np.ndarray, reference: np.ndarray,
                 tolerance: float) -> slice:
    """The longest run of samples whose ``reference`` (2, samples) is within ``tolerance`` [m]
    of the pattern at ``time`` [s] on both axes: the scan's span of a bag that holds others
    too (a scan switched live, the references before)."""
    near = np.max(np.abs(pattern.points(time)[:, 0] - reference), axis=0) <= tolerance
    edges = np.flatnonzero(np.diff(np.concatenate(([0], near.astype(np.int8), [0]))))
    starts, ends = edges[::2], edges[1::2]
    if starts.size == 0:
        return slice(0, 0)
    longest = int(np.argmax(ends - starts))
    return slice(int(starts[longest]), int(ends[longest]))


def fitted_pattern(kind: str, rate: float, lines: int, turnaround: float, retrace: bool,
                   reference: np.ndarray, velocity: np.ndarray | None = None) -> ScanPattern:
    """The pattern whose size and centre the references (2, samples) give: their span (a
    raster's, a Lissajous figure's; a spiral's diameter within half a per cent); with their
    ``velocity``, a spiral's exactly: its centre where it rests, its size the largest diameter
    about it."""
    low, high = reference.min(axis=1), reference.max(axis=1)
    centre, size = (low + high) / 2.0, float(high[0] - low[0])
    if kind == "spiral" and velocity is not None:  # at rest only at its centre, as it starts
        centre = reference[:, int(np.argmin(np.hypot(*velocity)))]
        size = 2.0 * float(np.max(np.hypot(*(reference - centre[:, None]))))
    return ScanPattern(kind, size, rate, lines, turnaround, retrace,
                       (float(centre[0]), float(centre[1])))


def read_scan_run(path: str | os.PathLike[str], kind: str, rate: float, lines: int,
                  namespace: str = "/", joints: Sequence[str] = ("x", "y"),
                  turnaround: float = 0.2, retrace: bool = False) -> ScanRun:
    """A bag of an XY loop as a ScanRun of the scan's span (:func:`matched_span`), its time
    from a frame's start (:func:`frame_offset`), each sample's reference the references
    interpolated at its stamp.

    The pattern is fitted twice: on the samples between the first and the last reference,
    then on the span where the first fit matches (within SPAN_TOLERANCE of its size), so that
    a bag holding another scan too (one switched live) gives this one's frames.

    Parameters
    ----------
    path : str or os.PathLike
        A bag directory, or a single .mcap/.db3 file.
    kind, rate, lines, turnaround, retrace
        The scan's, as the generator's parameters said (ScanPattern).
    namespace : str, optional
        The loop's namespace; ``/`` by default.
    joints : sequence of str, optional
        Fast then slow; ('x', 'y') by default.

    Returns
    -------
    ScanRun
        Its commands the plant's efforts (NaN without), ``position`` the readings.

    Raises
    ------
    ValueError
        No displacement and reference of both joints under the namespace, or none matching
        the pattern.
    """
    tables = [load_run(path, namespace, joint) for joint in joints]
    if not all(t[DISPLACEMENT] and t[REFERENCE] for t in tables):
        raise ValueError(f"{path}: no {DISPLACEMENT} and {REFERENCE} of {', '.join(joints)}"
                         f" under namespace {namespace}")
    stamps = tables[0][DISPLACEMENT]["stamp"]
    efforts = [t[DISPLACEMENT].get("effort") for t in tables]
    command = (np.array([np.append(e[1:], np.nan) for e in efforts])
               if all(e is not None for e in efforts) else np.full((len(joints), stamps.size),
                                                                   np.nan))
    referenced = ((stamps >= max(t[REFERENCE]["stamp"][0] for t in tables))
                  & (stamps <= min(t[REFERENCE]["stamp"][-1] for t in tables)))
    stamps, command = stamps[referenced], command[:, referenced]
    displacement = np.array([t[DISPLACEMENT]["position"][referenced] for t in tables])
    unmatched = f"{path}: no references of a {kind} scan at {rate:g} Hz of {lines} lines"
    if stamps.size < 2:
        raise ValueError(unmatched)
    time = (stamps - stamps[0]) * 1e-9
    reference, velocity = (np.array([np.interp(stamps, t[REFERENCE]["stamp"], t[REFERENCE][name])
                                     for t in tables]) for name in ("position", "velocity"))
    period = float(np.median(np.diff(time)))
    span = slice(0, time.size)
    for exact in (False, True):  # on all the referenced samples (their span), then on the span
        pattern = fitted_pattern(kind, rate, lines, turnaround, retrace, reference[:, span],
                                 velocity[:, span] if exact else None)
        tolerance = SPAN_TOLERANCE * pattern.size
        offset = frame_offset(pattern, time[span], reference[:, span], period, tolerance)
        span = matched_span(pattern, time - offset, reference, tolerance)
        if span.stop - span.start < 2:
            raise ValueError(unmatched)
    return ScanRun(time[span] - offset, reference[:, span], displacement[:, span],
                   displacement[:, span], command[:, span], pattern, tuple(joints))


def displacement_joints(path: str | os.PathLike[str], namespace: str = "/") -> list[str]:
    """The joints the bag's first displacement names ([] without one): several for a stage of
    several axes."""
    topic = namespace.rstrip("/") + "/" + DISPLACEMENT
    for _, _, _, data in read_bag(path, [topic]):
        return list(cdr.parse_joint_state(data)[1])
    return []


def write_axes_record(path: str | os.PathLike[str], joints: Sequence[str], readings: np.ndarray,
                      commands: np.ndarray, period: float, namespace: str = "/") -> Path:
    """An open-loop record of several axes as the plant publishes it: displacement of
    ``joints``, ``readings`` (axes, samples) [m] at k ``period`` [s], each effort the command
    of ``commands`` (axes, samples) [V] held over the step that ended at the sample."""
    topic = namespace.rstrip("/") + "/" + DISPLACEMENT
    writer = cdr.JointStateWriter(list(joints), frame_id=joints[0], efforts=len(joints))
    held = np.concatenate([np.zeros((len(joints), 1)), commands[:, :-1]], axis=1)
    with BagWriter(path) as bag:
        bag.add_topic(topic, TOPIC_TYPES[DISPLACEMENT])
        for k in range(readings.shape[1]):
            ns = round(k * period * 1e9)
            bag.write(topic, writer.pack(ns, readings[:, k].tolist(), held[:, k].tolist()), ns)
    return Path(path)


def read_axes_record(path: str | os.PathLike[str], joints: Sequence[str],
                     namespace: str = "/") -> tuple[np.ndarray, np.ndarray, float]:
    """An open-loop record of several axes: the readings (axes, samples) [m], the commands
    (axes, samples) [V] each held over the step after its sample (the next sample's effort;
    the last sample left out), and the median sample period [s].

    Raises
    ------
    ValueError
        No displacement of every joint with efforts under the namespace.
    """
    tables = [load_run(path, namespace, joint)[DISPLACEMENT] for joint in joints]
    if not all(t and t.get("effort") is not None and t["stamp"].size > 2 for t in tables):
        raise ValueError(f"{path}: no {DISPLACEMENT} of {', '.join(joints)} with the commands"
                         f" held (efforts) under namespace {namespace}")
    readings = np.array([t["position"][:-1] for t in tables])
    commands = np.array([t["effort"][1:] for t in tables])
    return readings, commands, float(np.median(np.diff(tables[0]["stamp"]))) * 1e-9
