"""Writing rosbag2 bags without rclpy: ``BagWriter`` takes serialized (CDR) messages.

A bag is a directory holding ``metadata.yaml`` (rosbag2 format version 9, as Jazzy writes) and
one ``<name>_0.mcap`` (profile ``ros2``, schemas ``ros2msg``, messages ``cdr``), so ``ros2 bag
info/play``, rosbags and the mcap tools read it.

What survives a SIGKILL of the writer: every chunk flushed so far, i.e. all messages but those
of the last ``flush_period`` seconds (or ``chunk_size`` bytes), because ``BagWriter`` flushes a
chunk to the OS at least that often and then rewrites ``metadata.yaml`` with the counts of what
is in the file. The file then lacks its summary and footer (``bags.repair``). A power loss can
lose more: nothing is fsync'ed, to keep the write cost per message small. A thread of the
writer's own writes the file and metadata.yaml (``BackgroundFile``): ``write`` never waits on
the disk.
"""

from __future__ import annotations

import os
import re
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from piezo_control.bags.background_file import BackgroundFile, replace_text
from piezo_control.bags.definitions import full_name, message_definition
from piezo_control.bags.mcap_file import McapFile

METADATA_FILE = "metadata.yaml"
BAG_VERSION = 9  # the rosbag2 metadata version of Jazzy
ROS_DISTRO = "jazzy"
SERIALIZATION = "cdr"
MCAP_LIBRARY = "piezo_control.bag"  # the writer's name in each file's header, as in older bags
PLACEHOLDER = 7 * 10**18  # the first of metadata.yaml's placeholder figures (_metadata_text)

# libyaml's emitter where PyYAML has it: the same document as yaml.safe_dump (long quoted strings
# fold at other points) in a tenth of the time; BagWriter rewrites metadata.yaml at every flush.
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _yaml_text(data: Any) -> str:
    return yaml.dump(data, Dumper=_YAML_DUMPER, sort_keys=False)


def _template(text: str, count: int) -> list[str] | None:
    """``text`` split around its placeholders (odd items), if it holds placeholders 0 .. count-1
    and nothing else like them: duration, start and total twice (the bag's and its file's),
    each topic's count once."""
    parts = re.split(f"({PLACEHOLDER // 10**15}\\d{{15}})", text)
    found = [int(part) - PLACEHOLDER for part in parts[1::2]]
    wanted = sorted([0, 0, 1, 1, 2, 2, *range(3, count)])
    return parts if sorted(found) == wanted else None


def format_qos(profiles: Sequence[Mapping[str, Any]]) -> str:
    """offered_qos_profiles as rosbag2 stores it: a YAML list inside a string ('' if none).

    Parameters
    ----------
    profiles : sequence of mapping
        The publishers' QoS profiles, as rosbag2's YAML names their fields.

    Returns
    -------
    str
    """
    return _yaml_text(list(map(dict, profiles))) if profiles else ""


@dataclass
class _Topic:
    name: str
    msgtype: str
    offered_qos_profiles: str
    type_hash: str
    channel_id: int
    count: int = 0


class BagWriter:
    """Writes one rosbag2 bag directory; ``write`` takes already serialized (CDR) messages.

    A chunk is flushed to the file when it holds ``chunk_size`` bytes or is ``flush_period``
    seconds old (checked in ``write`` and ``poll``), and ``metadata.yaml`` is rewritten after
    each flush, so a killed writer leaves a bag that is readable up to the last flush.

    Parameters
    ----------
    path : str or os.PathLike
        The bag directory: created, or empty.
    chunk_size : int, optional
        A chunk's size that flushes it [bytes]; 1 MiB by default.
    flush_period : float, optional
        A chunk's age that flushes it [s]; 0.5 s by default.
    file_name : str or None, optional
        The .mcap file's name; None: ``<directory name>_0.mcap``.

    Raises
    ------
    FileExistsError
        ``path`` exists and is not empty.
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = 1024 * 1024,
                 flush_period: float = 0.5, file_name: str | None = None) -> None:
        self.path = Path(path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"bag directory {self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.file_name = file_name or f"{self.path.name}_0.mcap"
        self.chunk_size = chunk_size
        self.flush_period = flush_period
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._last_flush = time.monotonic()
        self._file = BackgroundFile(self.path / self.file_name)  # closed by close()
        self._mcap = McapFile(self._file, profile="ros2", library=MCAP_LIBRARY)
        self.closed = False
        self._template: tuple[int, list[str] | None] | None = None  # see _metadata_text
        replace_text(self.path / METADATA_FILE, self._metadata_text())  # a bag from the start

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def counts(self) -> dict[str, int]:
        """Messages written, by topic."""
        return {name: topic.count for name, topic in self._topics.items()}

    def add_topic(self, name: str, msgtype: str, offered_qos_profiles: str = "",
                  type_hash: str = "") -> None:
        """Register a topic (absolute name, 'pkg/msg/Name'); can be called between writes.

        Parameters
        ----------
        name : str
            The topic's absolute name.
        msgtype : str
            'pkg/Name' or 'pkg/msg/Name'.
        offered_qos_profiles : str, optional
            As :func:`format_qos` gives it; '' by default.
        type_hash : str, optional
            The type's RIHS01 hash; '' by default.

        Raises
        ------
        ValueError
            The topic is registered with another type.
        """
        msgtype = full_name(msgtype)
        if name in self._topics:
            if self._topics[name].msgtype != msgtype:
                raise ValueError(f"topic {name} already has type {self._topics[name].msgtype}")
            return
        if msgtype not in self._schemas:
            self._schemas[msgtype] = self._mcap.register_schema(
                msgtype, "ros2msg", message_definition(msgtype).encode())
        channel_id = self._mcap.register_channel(
            name, SERIALIZATION, self._schemas[msgtype],
            {"offered_qos_profiles": offered_qos_profiles, "topic_type_hash": type_hash})
        self._topics[name] = _Topic(name, msgtype, offered_qos_profiles, type_hash, channel_id)

    def write(self, topic: str, data: bytes, log_time_ns: int,
              publish_time_ns: int | None = None) -> None:
        """One serialized message of a registered topic; may flush the chunk.

        Parameters
        ----------
        topic : str
            Its absolute name.
        data : bytes
            The CDR message.
        log_time_ns : int
            [ns].
        publish_time_ns : int or None, optional
            [ns]; None: the log time.
        """
        entry = self._topics[topic]
        self._mcap.add_message(entry.channel_id, log_time_ns, data,
                               log_time_ns if publish_time_ns is None else publish_time_ns,
                               entry.count)
        entry.count += 1
        if (len(self._mcap.chunk) >= self.chunk_size
                or time.monotonic() - self._last_flush >= self.flush_period):
            self._hand_over()

    def poll(self) -> None:
        """Flush if the open chunk is older than flush_period (call it when idle, too)."""
        if time.monotonic() - self._last_flush >= self.flush_period:
            self._hand_over()

    def flush(self) -> None:
        """Write the open chunk to the file, then metadata.yaml matching the file's content;
        return when both are written."""
        self._hand_over()
        self._file.wait()

    def _hand_over(self) -> None:
        """The open chunk, then metadata.yaml, to the writing thread."""
        self._mcap.flush()
        self._file.flush()
        self._last_flush = time.monotonic()
        self._write_metadata()

    def close(self) -> dict[str, int]:
        """Finish the MCAP file (summary, footer) and write the final metadata; the counts."""
        if not self.closed:
            self.closed = True
            self._mcap.flush()  # the last chunk first: the metadata below covers it
            # As rosbag2's MCAP plugin: the bag's metadata also inside the MCAP file.
            self._mcap.add_metadata("rosbag2", {
                "serialized_metadata": _yaml_text(self._metadata()["rosbag2_bagfile_information"]),
                "ROS_DISTRO": ROS_DISTRO})
            self._mcap.finish()
            self._write_metadata()
            self._file.close()
        return self.counts

    def _figures(self) -> tuple[int, ...]:
        """What metadata.yaml says of the content: duration, start, message count, and each
        topic's count, in the order of _metadata's arguments."""
        start = self._mcap.start_ns or 0
        duration = self._mcap.end_ns - start if self._mcap.start_ns is not None else 0
        counts = [topic.count for topic in self._topics.values()]
        return (duration, start, sum(counts), *counts)

    def _metadata(self, figures: Sequence[int] | None = None) -> dict[str, Any]:
        duration, start, total, *counts = self._figures() if figures is None else figures
        return {"rosbag2_bagfile_information": {
            "version": BAG_VERSION,
            "storage_identifier": "mcap",
            "duration": {"nanoseconds": duration},
            "starting_time": {"nanoseconds_since_epoch": start},
            "message_count": total,
            "topics_with_message_count": [
                {"topic_metadata": {"name": topic.name, "type": topic.msgtype,
                                    "serialization_format": SERIALIZATION,
                                    "offered_qos_profiles": topic.offered_qos_profiles,
                                    "type_description_hash": topic.type_hash},
                 "message_count": count}
                for topic, count in zip(self._topics.values(), counts)],
            "compression_format": "",
            "compression_mode": "",
            "relative_file_paths": [self.file_name],
            "files": [{"path": self.file_name,
                       "starting_time": {"nanoseconds_since_epoch": start},
                       "duration": {"nanoseconds": duration},
                       "message_count": total}],
            "custom_data": {},
            "ros_distro": ROS_DISTRO,
        }}

    def _metadata_text(self) -> str:
        """metadata.yaml of what is written so far: dumped once per set of topics with a
        placeholder for each figure, then filled in (a dump at every flush took most of a
        millisecond of the interpreter, the loop's as much as the writing thread's)."""
        figures = self._figures()
        if self._template is None or self._template[0] != len(figures):
            self._template = (len(figures), _template(
                _yaml_text(self._metadata([PLACEHOLDER + i for i in range(len(figures))])),
                len(figures)))
        template = self._template[1]
        if template is None:  # a placeholder's digits elsewhere in the text: dump each time
            return _yaml_text(self._metadata(figures))
        return "".join(part if i % 2 == 0 else str(figures[int(part) - PLACEHOLDER])
                       for i, part in enumerate(template))

    def _write_metadata(self) -> None:
        """metadata.yaml of what is written so far, after it."""
        self._file.replace(self.path / METADATA_FILE, self._metadata_text())
