"""Timing probe of the plant for `piezo bench loop` (plant parameter ``timing_output``).

Records, on the monotonic clock of the plant's process, when each sample was taken (its tick)
and when each voltage_command arrived there; writes both to an .npz when the process exits.
The n-th command answers the n-th sample (the controller answers every sample once, in
order), which is how the benchmark pairs them for the latency.
"""

from __future__ import annotations

import atexit
import time
from array import array
from collections.abc import Callable
from typing import Any

import numpy as np
from rclpy.node import Node
from std_msgs.msg import Float64


class TimingProbe:
    def __init__(self, node: Node, path: str) -> None:
        self.path = path
        self.ticks = array("d")
        self.arrivals = array("d")
        # Its own subscription, so the plant's callback stays as it is; same process and
        # executor, so an arrival is seen when the plant's own callback sees it.
        node.create_subscription(Float64, "voltage_command", self._on_command, 10)
        atexit.register(self.save)

    def wrap(self, tick: Callable[[int, Any], None]) -> Callable[[int, Any], None]:
        def timed(k: int, stamp: Any) -> None:
            self.ticks.append(time.monotonic())
            tick(k, stamp)
        return timed

    def _on_command(self, msg: Float64) -> None:
        self.arrivals.append(time.monotonic())

    def save(self) -> None:
        np.savez(self.path, ticks=np.frombuffer(self.ticks), arrivals=np.frombuffer(self.arrivals))
