"""Whether the plant applies the controller's commands, from its samples' effort.

A sample's effort is the command the plant held over the period before it: the answer to the
sample before or, that answer late, an older one or the forecast (eq. (P1)) of it, which may lie
beyond the commands sent. An effort of exactly 0 V, a plant's hold (its command watchdog,
inactive), while none of the last HOLD_WINDOW commands sent was within HOLD_TOLERANCE of it, is a
plant not applying them: an open loop, which stays open while the plant holds 0 V.
"""

from __future__ import annotations

import logging
from collections import deque
from collections.abc import Callable, Sequence

HOLD_WINDOW = 3
HOLD_TOLERANCE = 0.01  # [V]


def applied(effort: float, sent: Sequence[float]) -> bool:
    """Whether ``effort`` [V], the command a plant says it held, says it applied the last
    commands ``sent`` [V] (see HOLD_WINDOW); True without a command sent."""
    return effort != 0.0 or not sent or any(abs(command) <= HOLD_TOLERANCE for command in sent)


class PlantHold:
    """The commands sent and whether the loop is open; ``log(level, message)`` says when it
    opens and when it closes.

    Parameters
    ----------
    log : callable
        ``log(level, message)``.
    """

    def __init__(self, log: Callable[[int, str], None]) -> None:
        self.log = log
        self.sent: deque[float] = deque(maxlen=HOLD_WINDOW)  # the latest commands output [V]
        self.open_samples = 0  # the samples the plant's effort said it was not applying them
        self.opened = False  # the last sample's loop was open

    def closed(self, effort: float) -> bool:
        """Whether the sample of ``effort`` [V] (NaN: not said) closes the loop."""
        return effort != 0.0 if self.opened else applied(effort, self.sent)

    def note(self, closed: bool, effort: float) -> None:
        """Count an open loop's sample; log once when the loop opens and once when it closes."""
        opened = not closed
        self.open_samples += opened
        if opened and not self.opened:
            self.log(logging.WARNING, f"the plant held {effort:g} V, not the commands sent"
                     f" ({min(self.sent):g} V to {max(self.sent):g} V): an open loop, the law"
                     " neither integrates nor adapts nor learns")
        elif self.opened and not opened:
            self.log(logging.INFO, f"the plant applies the commands again ({effort:g} V): the"
                     " law goes on from its held state")
        self.opened = opened
