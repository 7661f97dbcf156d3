"""Timing probe of the plant for `piezo bench loop` (plant parameter ``timing_output``).

Records, on the monotonic clock of the plant's process, when each sample was taken (its tick)
and when each voltage_command arrived there (the plant's own command callback calls
``arrived``: a subscription of its own would be a second delivery of every command, work the
plant does not do without the probe); writes both to an .npz when the process exits.
The n-th command answers the n-th sample (the controller answers every sample once, in
order), which is how the benchmark pairs them for the latency.
"""

from __future__ import annotations

import atexit
import time
from array import array
from collections.abc import Callable

import numpy as np


class TimingProbe:
    """The plant's tick and command-arrival times, written to an .npz at exit.

    Parameters
    ----------
    path : str
        The .npz file (``ticks`` and ``arrivals`` [s], monotonic clock).
    """

    def __init__(self, path: str) -> None:
        self.path = path
        self.ticks = array("d")
        self.arrivals = array("d")
        atexit.register(self.save)

    def wrap(self, tick: Callable[[int, int], None]) -> Callable[[int, int], None]:
        """``tick`` that first records its time.

        Parameters
        ----------
        tick : callable
            The loop's ``tick(k, stamp_ns)``.

        Returns
        -------
        callable
            The same call, timed.
        """
        def timed(k: int, stamp_ns: int) -> None:
            self.ticks.append(time.monotonic())
            tick(k, stamp_ns)
        return timed

    def arrived(self, now: float) -> None:
        """A command arrived at ``now`` [s, monotonic]."""
        self.arrivals.append(now)

    def save(self) -> None:
        """Write the times recorded so far."""
        np.savez(self.path, ticks=np.frombuffer(self.ticks), arrivals=np.frombuffer(self.arrivals))
