"""The recorder node's parameters: its typed configuration and table.
"""

from __future__ import annotations

from dataclasses import dataclass

from piezo_control.params import interface
from piezo_control.params.config import Config, parameter, table


@dataclass(frozen=True)
class RecorderConfig(Config):
    """The recorder node's configuration: one field a parameter (its unit, range and
    description in :data:`RECORDER_PARAMS`, listed in docs/interface.md)."""

    output: str = parameter(
        "", "", "bag directory; empty: recording_<YYYY_MM_DD-HH_MM_SS>; a new value closes the"
        " current bag and records on in the new one")
    topics: list[str] = parameter(list(interface.RECORDED_TOPICS), "",
                                  "topics to record; relative names resolve in the node's"
                                  " namespace", read_only=True)
    qos_depth: int = parameter(1000, "", "history depth of each subscription (messages)", 1,
                               100000, read_only=True)
RECORDER_PARAMS = table(RecorderConfig)
