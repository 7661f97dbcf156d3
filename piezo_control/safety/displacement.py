"""The controller's checks of each displacement sample (joint, finite value, stamps strictly
increasing) and its dt, the reasons a sample is dropped, and what is said of the drops
(:class:`DropLog`); the controller runtime (piezo_control.control.runtime) counts them.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence

MAX_GAP_PERIODS = 5  # a stamp gap above this many periods (a pause, a restart) uses the nominal

# Why a displacement sample is dropped (the keys of ControllerRuntime.dropped).
WRONG_JOINT = "wrong_joint"  # the joint is not in name[]
EMPTY = "empty"  # no position for the joint
NON_FINITE = "non_finite"
DUPLICATE = "duplicate_stamp"
OUT_OF_ORDER = "out_of_order_stamp"
MALFORMED = "malformed"  # bytes that are no JointState
DROP_REASONS = (WRONG_JOINT, EMPTY, NON_FINITE, DUPLICATE, OUT_OF_ORDER, MALFORMED)
# The likely cause, said with the reason (wrong_joint's detail names both joints).
DROP_HINTS = {EMPTY: "no position for the joint", NON_FINITE: "a sensor fault?",
              DUPLICATE: "unstamped samples?",
              OUT_OF_ORDER: "two publishers, or a clock that went back?",
              MALFORMED: "bytes that are no JointState"}
HEALTHY_SAMPLES = 100  # samples used in a row: the drops said are over


class DropLog:
    """What to say of dropped displacement samples, for a log read by people: each reason once
    (with its count and likely cause) until the stream is healthy again, HEALTHY_SAMPLES used
    in a row, which is said too. A watchdog trip that only the drops caused (every sample since
    the last one used dropped, e.g. unstamped samples, all duplicates) is said once as well,
    not at each of the trips that follow each sample the restart lets through."""

    def __init__(self) -> None:
        self._clear()

    def _clear(self) -> None:
        self.counts: Counter[str] = Counter()  # since the stream was last healthy
        self.details: dict[str, str] = {}
        self.new: set[str] = set()  # reasons not said yet
        self.since_used = 0  # drops since the last sample used
        self.streak = 0  # samples used in a row
        self.starved_said = False

    def dropped(self, reason: str, detail: str = "") -> None:
        """A sample dropped.

        Parameters
        ----------
        reason : str
            One of DROP_REASONS.
        detail : str, optional
            What to say of it; '' (the default) says DROP_HINTS' likely cause.
        """
        if reason not in self.counts:
            self.new.add(reason)
        self.counts[reason] += 1
        self.details[reason] = detail or DROP_HINTS.get(reason, "")
        self.since_used += 1
        self.streak = 0

    def used(self) -> str | None:
        """A sample used; the message once the drops said are over.

        Returns
        -------
        str or None
            After HEALTHY_SAMPLES used in a row following drops, what to log; else None.
        """
        self.since_used = 0
        self.streak += 1
        if self.streak < HEALTHY_SAMPLES or not self.counts:
            return None
        said = ", ".join(f"{reason} {n}" for reason, n in self.counts.items())
        self._clear()  # healthy: anything dropped next is news
        return f"displacement used again, {HEALTHY_SAMPLES} samples in a row, after drops ({said})"

    def news(self) -> str | None:
        """The reasons dropped since the last call and not said yet, with counts and causes.

        Returns
        -------
        str or None
            What to log; None if nothing new was dropped.
        """
        if not self.new:
            return None
        said = "; ".join(f"{reason} ({self.details[reason]}), {self.counts[reason]} so far"
                         for reason in self.counts if reason in self.new)
        self.new.clear()
        return f"displacement dropped: {said}"

    def stopped(self, message: str) -> str | None:
        """The watchdog's ``message`` as it trips: always for a stream that went silent; for one
        starved by drops, once, saying so.

        Parameters
        ----------
        message : str
            The watchdog's message.

        Returns
        -------
        str or None
            What to log; None for a repeated trip of a starved stream.
        """
        if not self.since_used:
            return message
        if self.starved_said:
            return None
        self.starved_said = True
        return f"{message}: every sample since the last one used was dropped"


def joint_value(names: Sequence[str], values: Sequence[float], joint: str) -> float | str:
    """The joint's value, or the reason (WRONG_JOINT, EMPTY, NON_FINITE) it cannot be used.

    Parameters
    ----------
    names : sequence of str
        A JointState's name[].
    values : sequence of float
        Its position[] [m] (or any per-joint values).
    joint : str
        The joint wanted.

    Returns
    -------
    float or str
        The value, or the reason.
    """
    if joint not in names:
        return WRONG_JOINT
    index = names.index(joint)
    if len(values) <= index:
        return EMPTY
    value = float(values[index])
    return value if math.isfinite(value) else NON_FINITE


class DisplacementChecks:
    """The checks of each displacement sample: the joint's value is there and finite, the
    stamps strictly increase. ``accept`` gives (x1, dt), or the reason it drops the sample.

    Parameters
    ----------
    joint : str
        The joint controlled.
    period : float
        The nominal sample period [s].
    """

    def __init__(self, joint: str, period: float) -> None:
        self.joint = joint
        self.period = period
        self.previous_ns: int | None = None

    def accept(self, names: Sequence[str], positions: Sequence[float], stamp_ns: int,
               restart: bool) -> tuple[float, float] | str:
        """(x1, dt) of a usable sample, else the reason (DROP_REASONS) it is dropped. dt is the
        stamps' difference, or the nominal period for the first sample and after a gap of over
        MAX_GAP_PERIODS periods. ``restart``: after an outage any stamp starts the stream
        again, as a restarted plant may restart its clock (simulated time) and its samples
        must not all look out of order.

        Parameters
        ----------
        names : sequence of str
            The sample's name[].
        positions : sequence of float
            Its position[] [m].
        stamp_ns : int
            Its stamp [ns].
        restart : bool
            The stream restarts (after an outage).

        Returns
        -------
        (float, float) or str
            (x1 [m], dt [s]), or the reason it is dropped.
        """
        x1 = joint_value(names, positions, self.joint)
        if isinstance(x1, str):
            return x1
        continuing = self.previous_ns is not None and not restart
        dt = self.period
        if continuing:
            if stamp_ns == self.previous_ns:
                return DUPLICATE
            if stamp_ns < self.previous_ns:
                return OUT_OF_ORDER
            gap = (stamp_ns - self.previous_ns) * 1e-9
            if gap <= MAX_GAP_PERIODS * self.period:
                dt = gap
        self.previous_ns = stamp_ns
        return x1, dt
