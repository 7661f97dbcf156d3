"""Scans as rosbag2 bags and back: an offline scan is written as the nodes' XY loop publishes
it (displacement naming both joints, a position and an effort each; reference points naming
both), and a bag of such a loop is read back as a ScanRun on its pattern's frame.

A bag does not say the pattern's kind, rate or lines (the generator's parameters): the reader
is told them, takes the size and centre from the references, and finds where a frame starts by
fitting the pattern to the references (:func:`frame_offset`).
"""

from __future__ import annotations

import os
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from piezo_control.analysis.scan_simulation import ScanRun
from piezo_control.bags import cdr
from piezo_control.bags.reader import load_run
from piezo_control.bags.writer import BagWriter
from piezo_control.params.interface import DISPLACEMENT, REFERENCE, TOPIC_TYPES
from piezo_control.references.scan import ScanPattern

FITTED = 400  # references the frame's start is fitted on


def write_scan_run(run: ScanRun, path: str | os.PathLike[str], namespace: str = "/") -> Path:
    """Write ``run`` as a bag of its joints, times its sample instants from 0 (sim time):
    displacement (each effort the command held over the step that ended at the sample) and
    reference, as the nodes' XY loop publishes them.

    Parameters
    ----------
    run : ScanRun
        The scan.
    path : str or os.PathLike
        The bag directory, new or empty.
    namespace : str, optional
        The topics' namespace; ``/`` by default.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    prefix = namespace.rstrip("/") + "/"
    joints = list(run.joints)
    samples = cdr.JointStateWriter(joints, frame_id=joints[0], efforts=len(joints))
    references = cdr.TrajectoryPointWriter(joints)
    points = run.pattern.points(run.time)  # xm', xm'' beside the run's xm
    held = np.concatenate([np.zeros((len(joints), 1)), run.command[:, :-1]], axis=1)
    stamps = np.round(run.time * 1e9).astype(np.int64).tolist()
    with BagWriter(path) as bag:
        for topic in (DISPLACEMENT, REFERENCE):
            bag.add_topic(prefix + topic, TOPIC_TYPES[topic])
        for k, ns in enumerate(stamps):
            bag.write(prefix + DISPLACEMENT,
                      samples.pack(ns, run.displacement[:, k].tolist(), held[:, k].tolist()), ns)
            bag.write(prefix + REFERENCE, references.pack(
                ns, run.reference[:, k].tolist(), points[:, 1, k].tolist(),
                points[:, 2, k].tolist(), ns), ns)
    return Path(path)


def frame_offset(pattern: ScanPattern, time: np.ndarray, reference: np.ndarray,
                 period: float) -> float:
    """The time [s] of a frame's start: the shift, in whole samples of ``period`` within one
    frame, that puts the pattern nearest ``reference`` (2, samples) at ``time`` [s] (least
    squares on FITTED of them, spread over the run)."""
    chosen = np.linspace(0, time.size - 1, min(FITTED, time.size)).astype(int)
    shifts = np.arange(int(round(pattern.frame_period / period))) * period
    t, r = time[chosen], reference[:, chosen]
    cost = [float(np.sum((pattern.points(t - shift)[:, 0] - r) ** 2)) for shift in shifts]
    return float(shifts[int(np.argmin(cost))])


def read_scan_run(path: str | os.PathLike[str], kind: str, rate: float, lines: int,
                  namespace: str = "/", joints: Sequence[str] = ("x", "y"),
                  turnaround: float = 0.2, retrace: bool = False) -> ScanRun:
    """A bag of an XY loop as a ScanRun, its time from a frame's start (:func:`frame_offset`),
    each sample's reference the references interpolated at its stamp.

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
        No displacement and reference of both joints under the namespace.
    """
    tables = [load_run(path, namespace, joint) for joint in joints]
    if not all(t[DISPLACEMENT] and t[REFERENCE] for t in tables):
        raise ValueError(f"{path}: no {DISPLACEMENT} and {REFERENCE} of {', '.join(joints)}"
                         f" under namespace {namespace}")
    stamps = tables[0][DISPLACEMENT]["stamp"]
    time = (stamps - stamps[0]) * 1e-9
    displacement = np.array([t[DISPLACEMENT]["position"] for t in tables])
    reference = np.array([np.interp(stamps, t[REFERENCE]["stamp"], t[REFERENCE]["position"])
                          for t in tables])
    if kind == "spiral":  # at rest only at its centre, where each frame starts
        speed = np.hypot(*(np.interp(stamps, t[REFERENCE]["stamp"], t[REFERENCE]["velocity"])
                           for t in tables))
        centre = reference[:, int(np.argmin(speed))]
        size = 2.0 * float(np.max(np.hypot(*(reference - centre[:, None]))))
    else:  # a raster's, a Lissajous figure's span
        low, high = reference.min(axis=1), reference.max(axis=1)
        centre, size = (low + high) / 2.0, float(high[0] - low[0])
    pattern = ScanPattern(kind, size, rate, lines, turnaround, retrace,
                          (float(centre[0]), float(centre[1])))
    period = float(np.median(np.diff(time)))
    shifted = time - frame_offset(pattern, time, reference, period)
    efforts = [t[DISPLACEMENT].get("effort") for t in tables]
    command = (np.array([np.append(e[1:], np.nan) for e in efforts])
               if all(e is not None for e in efforts) else np.full(displacement.shape, np.nan))
    return ScanRun(shifted, reference, displacement, displacement, command, pattern,
                   tuple(joints))
