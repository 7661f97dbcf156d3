"""An identification record taken apart at its rests: the stretches between them, each slow or
fast (the sections of piezo_control.references.excitation's program).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

RESTING = 0.25  # [s]: a command held this long separates two sections of a record
FAST_BAND = 0.025  # [s]: what a moving mean over this leaves of the command is its fast part
FAST_SHARE = 5e-3  # a section is fast if its fast part has more of its variance than this:
# the chirp's 1.3e-2, the sines' 1e-5 offline, 3e-3 through the nodes when the plant stalls


@dataclass(frozen=True)
class RecordSection:
    """A stretch of a record between its rests.

    Parameters
    ----------
    start : int
        Its first sample.
    stop : int
        Past its last.
    slow : bool
        Its command has next to nothing above 1 / FAST_BAND.
    """

    start: int  # its first sample
    stop: int  # past its last
    slow: bool  # its command has next to nothing above 1 / FAST_BAND

    def of(self, *signals: np.ndarray) -> tuple[np.ndarray, ...]:
        """Each signal's samples of this section."""
        return tuple(signal[self.start:self.stop] for signal in signals)


def record_sections(time: np.ndarray, u: np.ndarray) -> list[RecordSection]:
    """The stretches of a record between its rests (the command held for RESTING s or more),
    each slow or fast: the sections of an identification program
    (piezo_control.references.excitation). Fast is by the share of the variance a moving mean
    over FAST_BAND leaves, not by the largest step: through the nodes a late command shows as a
    step of a few samples' worth.

    Parameters
    ----------
    time : numpy.ndarray
        The sample times [s].
    u : numpy.ndarray
        The command at each [V].

    Returns
    -------
    list of RecordSection
        In order; the whole record as one fast section if it has none.
    """
    dt = float(np.median(np.diff(time)))
    held = np.concatenate([[False], np.diff(u) == 0.0, [False]])  # u_k == u_k-1
    edges = np.flatnonzero(np.diff(held.astype(np.int8)))
    rests = [(a, b) for a, b in zip(edges[::2], edges[1::2]) if (b - a) * dt >= RESTING]
    bounds = [0, *[k for rest in rests for k in rest], u.size]
    width = max(1, round(FAST_BAND / dt))
    sections = []
    for start, stop in zip(bounds[::2], bounds[1::2]):
        if stop - start > width:
            part = u[start:stop] - np.mean(u[start:stop])
            fast = part - np.convolve(part, np.ones(width) / width, mode="same")
            share = float(np.var(fast[width:-width]) / max(np.var(part), 1e-30))
            sections.append(RecordSection(int(start), int(stop), share <= FAST_SHARE))
    return sections or [RecordSection(0, u.size, False)]
