"""A log of /controller_state for the verbs that measure a running loop from outside it (`piezo
demo`, `piezo bench tracking`)."""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from piezo_control.bags import cdr
from piezo_control.params.interface import CONTROLLER_STATE, STREAM_DEPTH

if TYPE_CHECKING:
    from piezo_control.ros.client import RosClient


class ControllerStateLog:
    """The stamp and ``fields`` (names of params.interface.STATE_FIELDS) of every controller_state
    received. The messages are kept raw and read at ``take``, so that the subscriber takes little
    CPU from the loop it measures (on two cores it competes with the three nodes)."""

    def __init__(self, client: RosClient, fields: tuple[str, ...]) -> None:
        from sensor_msgs.msg import JointState

        self.fields = fields
        self.messages: list[bytes] = []
        client.node.create_subscription(JointState, f"/{CONTROLLER_STATE}",
                                        lambda data: self.messages.append(data), STREAM_DEPTH,
                                        raw=True)

    def clear(self) -> None:
        self.messages = []

    def take(self) -> dict[str, np.ndarray]:
        """The samples since the last take or clear: "stamp" [s] and each of ``fields``."""
        raw, self.messages = self.messages, []
        states = [cdr.parse_joint_state(data) for data in raw]
        index = [states[0][1].index(name) for name in self.fields] if states else []
        rows = [(stamp_ns * 1e-9, *(positions[i] for i in index))
                for stamp_ns, _, positions in states]
        columns = np.array(rows).reshape(-1, 1 + len(self.fields)).T
        return dict(zip(("stamp", *self.fields), columns))
