"""rosbag2 bags (MCAP storage) without rclpy: write, read back, repair, decode to numpy.

A bag is a directory holding ``metadata.yaml`` (rosbag2 format version 9, as Jazzy writes) and
one ``<name>_0.mcap`` (profile ``ros2``, schemas ``ros2msg``, messages ``cdr``), so ``ros2 bag
info/play``, rosbags and the mcap tools read it.

What survives a SIGKILL of the writer: every chunk flushed so far, i.e. all messages but those
of the last ``flush_period`` seconds (or ``chunk_size`` bytes), because ``BagWriter`` flushes a
chunk to the OS at least that often and then rewrites ``metadata.yaml`` with the counts of what
is in the file. The file then lacks its summary and footer; ``repair(path)`` rebuilds a complete
MCAP file and ``metadata.yaml`` from the intact records. A power loss can lose more: nothing is
fsync'ed, to keep the write cost per message small.

Writing needs ``mcap`` and ``PyYAML``; reading and decoding need ``rosbags``. Decoding takes
the numbers of all messages of a topic at once when they share one CDR layout (``CdrLayout``),
as the package's own do, and deserializes them one by one otherwise.
"""

from __future__ import annotations

import importlib.util
import os
import re
import shutil
import sys
import time
from collections.abc import Iterable, Iterator, Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

from piezo_control.core.interface import JOINT, LOOP_TOPICS

METADATA_FILE = "metadata.yaml"
BAG_VERSION = 9  # the rosbag2 metadata version of Jazzy
ROS_DISTRO = "jazzy"
SERIALIZATION = "cdr"
_MCAP_MAGIC = b"\x89MCAP0\r\n"
# The chunking is done by BagWriter (by size and by age), so mcap's own size trigger is off.
_NO_AUTO_CHUNK = 2**62

# --- message definitions, assembled as rosbag2's LocalMessageDefinitionSource does -------------

_PRIMITIVES = frozenset({"bool", "byte", "char", "float32", "float64", "int8", "uint8", "int16",
                         "uint16", "int32", "uint32", "int64", "uint64", "string"})
_FIELD_TYPE = re.compile(r"(?:^|\n)\s*([a-zA-Z0-9_/]+)(?:\[[^\]]*\])?\s+")
_DELIMITER = "=" * 80 + "\n"

# Used when the ROS message packages are not installed (comments stripped, fields as shipped).
_BUILTIN_DEFINITIONS = {
    "builtin_interfaces/msg/Time": "int32 sec\nuint32 nanosec\n",
    "builtin_interfaces/msg/Duration": "int32 sec\nuint32 nanosec\n",
    "std_msgs/msg/Header": "builtin_interfaces/Time stamp\nstring frame_id\n",
    "std_msgs/msg/Float64": "float64 data\n",
    "sensor_msgs/msg/JointState": (
        "std_msgs/Header header\n\nstring[] name\nfloat64[] position\nfloat64[] velocity\n"
        "float64[] effort\n"),
    "trajectory_msgs/msg/JointTrajectory": (
        "std_msgs/Header header\n\nstring[] joint_names\n\nJointTrajectoryPoint[] points\n"),
    "trajectory_msgs/msg/JointTrajectoryPoint": (
        "float64[] positions\nfloat64[] velocities\nfloat64[] accelerations\nfloat64[] effort\n\n"
        "builtin_interfaces/Duration time_from_start\n"),
    "diagnostic_msgs/msg/DiagnosticArray": (
        "std_msgs/Header header\nDiagnosticStatus[] status\n"),
    "diagnostic_msgs/msg/DiagnosticStatus": (
        "byte OK=0\nbyte WARN=1\nbyte ERROR=2\nbyte STALE=3\n\nbyte level\nstring name\n"
        "string message\nstring hardware_id\nKeyValue[] values\n"),
    "diagnostic_msgs/msg/KeyValue": "string key\nstring value\n",
}


def _full_name(msgtype: str) -> str:
    """'pkg/Name' or 'pkg/msg/Name' -> 'pkg/msg/Name'."""
    parts = msgtype.split("/")
    return f"{parts[0]}/msg/{parts[1]}" if len(parts) == 2 else msgtype


def _share_dirs(package: str) -> Iterator[Path]:
    """Where share/<package> may be: the ament index, this prefix, the module's install prefix."""
    try:
        from ament_index_python.packages import get_package_share_directory

        yield Path(get_package_share_directory(package))
    except (ImportError, LookupError, OSError):
        pass  # no ament index or AMENT_PREFIX_PATH unset (a pip install of the ROS wheels)
    yield Path(sys.prefix) / "share" / package
    spec = importlib.util.find_spec(package)
    if spec is not None and spec.origin is not None:
        for parent in Path(spec.origin).resolve().parents:
            yield parent / "share" / package


def _definition_text(msgtype: str) -> str:
    package, namespace, name = _full_name(msgtype).split("/")
    for share in _share_dirs(package):
        candidate = share / namespace / f"{name}.msg"
        if candidate.is_file():
            return candidate.read_text()
    try:
        return _BUILTIN_DEFINITIONS[_full_name(msgtype)]
    except KeyError:
        raise LookupError(f"no .msg definition found for {msgtype}") from None


def message_definition(msgtype: str) -> str:
    """The complete ``ros2msg`` text of a type: its .msg, then each dependency once, depth first,
    each after a line of 80 '=' and 'MSG: pkg/Name', in the order rosbag2 writes them."""
    seen: set[str] = set()

    def append(name: str) -> str:
        text = _definition_text(name)
        package = name.split("/")[0]
        result = text
        for dependency in sorted(_dependencies(text, package)):
            if dependency not in seen:
                seen.add(dependency)
                result += "\n" + _DELIMITER + f"MSG: {dependency}\n" + append(dependency)
        return result

    return append(msgtype)


def _dependencies(text: str, package: str) -> set[str]:
    found = set()
    for match in _FIELD_TYPE.finditer(text):
        field_type = match.group(1)
        if field_type not in _PRIMITIVES:
            found.add(field_type if "/" in field_type else f"{package}/{field_type}")
    return found


# libyaml's emitter where PyYAML has it: the same document as yaml.safe_dump (long quoted strings
# fold at other points) in a tenth of the time; BagWriter rewrites metadata.yaml at every flush.
_YAML_DUMPER = getattr(yaml, "CSafeDumper", yaml.SafeDumper)


def _yaml_text(data: Any) -> str:
    return yaml.dump(data, Dumper=_YAML_DUMPER, sort_keys=False)


def format_qos(profiles: Sequence[Mapping[str, Any]]) -> str:
    """offered_qos_profiles as rosbag2 stores it: a YAML list inside a string ('' if none)."""
    return _yaml_text(list(map(dict, profiles))) if profiles else ""


# --- writing ------------------------------------------------------------------------------------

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
    """

    def __init__(self, path: str | os.PathLike[str], *, chunk_size: int = 256 * 1024,
                 flush_period: float = 0.5, compression: str = "",
                 file_name: str | None = None) -> None:
        self.path = Path(path)
        if self.path.exists() and any(self.path.iterdir()):
            raise FileExistsError(f"bag directory {self.path} exists and is not empty")
        self.path.mkdir(parents=True, exist_ok=True)
        self.file_name = file_name or f"{self.path.name}_0.mcap"
        self.chunk_size = chunk_size
        self.flush_period = flush_period
        self._topics: dict[str, _Topic] = {}
        self._schemas: dict[str, int] = {}
        self._start_ns: int | None = None
        self._end_ns = 0
        self._pending = 0
        self._last_flush = time.monotonic()
        self._file = open(self.path / self.file_name, "wb")  # noqa: SIM115 (closed by close())
        self._mcap = Writer(self._file, chunk_size=_NO_AUTO_CHUNK,
                            compression=CompressionType[compression.upper() or "NONE"])
        self._mcap.start(profile="ros2", library="piezo_control.bag")
        self.closed = False
        self._write_metadata()  # a readable (empty) bag from the start

    def __enter__(self) -> BagWriter:
        return self

    def __exit__(self, *exc_info: object) -> None:
        self.close()

    @property
    def counts(self) -> dict[str, int]:
        return {name: topic.count for name, topic in self._topics.items()}

    def add_topic(self, name: str, msgtype: str, offered_qos_profiles: str = "",
                  type_hash: str = "") -> None:
        """Register a topic (absolute name, 'pkg/msg/Name'); can be called between writes."""
        msgtype = _full_name(msgtype)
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
        entry = self._topics[topic]
        self._mcap.add_message(entry.channel_id, log_time_ns, data,
                               log_time_ns if publish_time_ns is None else publish_time_ns,
                               sequence=entry.count)
        entry.count += 1
        if self._start_ns is None or log_time_ns < self._start_ns:
            self._start_ns = log_time_ns
        self._end_ns = max(self._end_ns, log_time_ns)
        self._pending += len(data)
        if self._pending >= self.chunk_size:
            self.flush()
        else:
            self.poll()

    def poll(self) -> None:
        """Flush if the open chunk is older than flush_period (call it when idle, too)."""
        if time.monotonic() - self._last_flush >= self.flush_period:
            self.flush()

    def flush(self) -> None:
        """Write the open chunk to the file, then metadata.yaml matching the file's content."""
        self._mcap.flush()
        self._pending = 0
        self._last_flush = time.monotonic()
        self._write_metadata()

    def close(self) -> dict[str, int]:
        """Finish the MCAP file (summary, footer) and write the final metadata; the counts."""
        if not self.closed:
            self.closed = True
            # As rosbag2's MCAP plugin: the bag's metadata also inside the MCAP file.
            self._mcap.add_metadata("rosbag2", {
                "serialized_metadata": _yaml_text(self._metadata()["rosbag2_bagfile_information"]),
                "ROS_DISTRO": ROS_DISTRO})
            self._mcap.finish()
            self._file.close()
            self._write_metadata()
        return self.counts

    def _metadata(self) -> dict[str, Any]:
        start = self._start_ns or 0
        duration = self._end_ns - start if self._start_ns is not None else 0
        total = sum(topic.count for topic in self._topics.values())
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
                 "message_count": topic.count}
                for topic in self._topics.values()],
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

    def _write_metadata(self) -> None:
        # Replaced atomically: a kill during the write leaves the previous metadata, never half.
        temporary = self.path / (METADATA_FILE + ".tmp")
        temporary.write_text(_yaml_text(self._metadata()))
        os.replace(temporary, self.path / METADATA_FILE)


# --- reading and repairing ----------------------------------------------------------------------

def read_bag(path: str | os.PathLike[str],
             topics: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, msgtype, log_time_ns, CDR bytes) in log-time order, from a bag directory (MCAP or
    sqlite3 storage, ours or ``ros2 bag record``'s) or a single .mcap/.db3 file."""
    from rosbags.rosbag2 import Reader

    wanted = None if topics is None else set(topics)
    unfinished = _unfinished_mcap(Path(path))
    if unfinished is not None:  # left by a killed writer: read its intact records in file order
        yield from _scan(unfinished, wanted)
        return
    with Reader(Path(path)) as reader:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for connection, log_time, data in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, log_time, bytes(data)


def _intact_records(file: Path) -> Iterator[Schema | Channel | Message]:
    """Schemas, channels and messages of an MCAP file, up to where a killed writer stopped."""
    with open(file, "rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, (Schema, Channel, Message)):
                    yield record
        except (McapError, EOFError, ValueError, OSError, KeyError):
            return  # a truncated last record: everything before it was yielded


def _scan(file: Path, wanted: set[str] | None) -> Iterator[tuple[str, str, int, bytes]]:
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    for record in _intact_records(file):
        if isinstance(record, Schema):
            schemas[record.id] = record.name
        elif isinstance(record, Channel):
            channels[record.id] = (record.topic, schemas[record.schema_id])
        elif wanted is None or channels[record.channel_id][0] in wanted:
            topic, msgtype = channels[record.channel_id]
            yield topic, msgtype, record.log_time, record.data


def _unfinished_mcap(path: Path) -> Path | None:
    """The MCAP file of a bag directory (or the file itself) if it lacks its footer."""
    files = sorted(path.glob("*.mcap")) if path.is_dir() else [path]
    if len(files) == 1 and files[0].suffix == ".mcap" and not is_complete(files[0]):
        return files[0]
    return None


def is_complete(file: Path) -> bool:
    """Whether an MCAP file ends with its footer's magic (i.e. was closed)."""
    with open(file, "rb") as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(_MCAP_MAGIC):
            return False
        stream.seek(-len(_MCAP_MAGIC), os.SEEK_END)
        return stream.read() == _MCAP_MAGIC


def repair(path: str | os.PathLike[str]) -> dict[str, int]:
    """Rebuild a bag left by a killed writer: a complete MCAP file holding the intact messages,
    and metadata.yaml counting them. Returns the message count per topic."""
    bag = Path(path)
    files = sorted(bag.glob("*.mcap"))
    if len(files) != 1:
        raise FileNotFoundError(f"expected one .mcap file in {bag}, found {len(files)}")
    source = files[0]
    staging = bag.parent / f".{bag.name}.repair"
    shutil.rmtree(staging, ignore_errors=True)
    schemas: dict[int, Schema] = {}
    channels: dict[int, Channel] = {}
    with BagWriter(staging, file_name=source.name, chunk_size=4 * 1024 * 1024,
                   flush_period=float("inf")) as writer:
        for record in _intact_records(source):
            if isinstance(record, Schema):
                schemas[record.id] = record
            elif isinstance(record, Channel):
                channels[record.id] = record
                writer.add_topic(record.topic, schemas[record.schema_id].name,
                                 record.metadata.get("offered_qos_profiles", ""),
                                 record.metadata.get("topic_type_hash", ""))
            else:
                writer.write(channels[record.channel_id].topic, record.data, record.log_time,
                             record.publish_time)
    counts = writer.counts
    os.replace(staging / source.name, source)
    os.replace(staging / METADATA_FILE, bag / METADATA_FILE)
    shutil.rmtree(staging)
    return counts


# --- fixed-layout messages: the numbers of many CDR messages at once ----------------------------

FieldPath = tuple[str | int, ...]  # attributes and sequence indices: ("points", 0, "positions")
_CDR_HEADER = 4  # the encapsulation (0x00 0x01: CDR, little-endian) and two option bytes
_LITTLE_ENDIAN_CDR = b"\x00\x01"
_NUMBER_DTYPES = {"bool": "?", "byte": "u1", "char": "u1", "int8": "i1", "uint8": "u1",
                  "int16": "<i2", "uint16": "<u2", "int32": "<i4", "uint32": "<u4",
                  "int64": "<i8", "uint64": "<u8", "float32": "<f4", "float64": "<f8"}


@dataclass(frozen=True, eq=False)
class CdrLayout:
    """Where the numbers of a little-endian CDR message lie, and the bytes that put them there:
    the encapsulation, every sequence count and every string. Messages of its type with its size
    and its structural bytes have their numbers at its offsets, so a topic of such messages is an
    (n, size) uint8 array whose fields are column slices."""

    size: int
    numbers: dict[FieldPath, tuple[int, np.dtype, int]]  # path -> offset, dtype, count
    structure: np.ndarray  # the indices of the structural bytes
    structure_bytes: np.ndarray  # their values in the message the layout was taken from

    def column(self, rows: np.ndarray, path: FieldPath) -> np.ndarray:
        """The field of every row, as an (n, count) array of the field's type in native order."""
        offset, dtype, count = self.numbers[path]
        raw = np.ascontiguousarray(rows[:, offset:offset + count * dtype.itemsize])
        return raw.view(dtype).astype(dtype.newbyteorder("="))

    def fill(self, rows: np.ndarray, path: FieldPath, values: Any) -> None:
        """Write values (n numbers, or n rows of count) into the field of every row."""
        offset, dtype, count = self.numbers[path]
        data = np.ascontiguousarray(values, dtype=dtype).reshape(len(rows), count)
        rows[:, offset:offset + count * dtype.itemsize] = data.view(np.uint8)

    def fits(self, rows: np.ndarray) -> bool:
        """Whether all rows (messages of this size) have this layout's structural bytes."""
        return bool(np.all(rows[:, self.structure] == self.structure_bytes))


def cdr_layout(fielddefs: Mapping[str, Any], msgtype: str, data: bytes) -> CdrLayout | None:
    """The layout of one message of msgtype (fielddefs as rosbags' Typestore.fielddefs), or None
    if it is no little-endian CDR rosbags would read whole, or has a part without one layout."""
    if data[:2] != _LITTLE_ENDIAN_CDR:
        return None
    walker = _LayoutWalker(fielddefs, data)
    try:
        walker.message(msgtype, ())
    except (KeyError, ValueError):  # an unknown type or field kind, or a truncated message
        return None
    if len(data) - walker.pos > 3:  # more than CDR's final padding: rosbags refuses it
        return None
    structure = np.fromiter((i for part in walker.structural for i in part), dtype=np.intp)
    return CdrLayout(len(data), walker.numbers, structure,
                     np.frombuffer(data, np.uint8)[structure])


class _LayoutWalker:
    """Walks a message as rosbags' CDR code does: a number aligned to its size, a count or a
    string length to 4, both relative to the end of the encapsulation; no alignment for the
    data of an empty sequence."""

    def __init__(self, fielddefs: Mapping[str, Any], data: bytes) -> None:
        self.fielddefs = fielddefs
        self.data = data
        self.pos = _CDR_HEADER
        self.numbers: dict[FieldPath, tuple[int, np.dtype, int]] = {}
        self.structural: list[range] = [range(len(_LITTLE_ENDIAN_CDR))]

    def message(self, msgtype: str, path: FieldPath) -> None:
        for name, description in self.fielddefs[msgtype][1]:
            self.field(description, (*path, name))

    def field(self, description: tuple[int, Any], path: FieldPath) -> None:
        from rosbags.interfaces import Nodetype

        kind, detail = description
        if kind == Nodetype.NAME:
            self.message(detail, path)
        elif kind == Nodetype.BASE and detail[0] == "string":
            start = self.take(self.length())
            self.structural.append(range(start, self.pos))
        elif kind == Nodetype.BASE:
            self.number(detail[0], 1, path)
        elif kind == Nodetype.SEQUENCE:
            count = self.length()
            element, _bound = detail
            if element[0] == Nodetype.BASE and element[1][0] in _NUMBER_DTYPES:
                self.number(element[1][0], count, path)
            else:
                for index in range(count):
                    self.field(element, (*path, index))
        else:  # fixed-size arrays: none in the package's types, so left to rosbags
            raise ValueError(f"no fixed layout for node type {kind}")

    def number(self, type_name: str, count: int, path: FieldPath) -> None:
        dtype = np.dtype(_NUMBER_DTYPES[type_name])
        if count:
            self.align(dtype.itemsize)
        self.numbers[path] = (self.take(count * dtype.itemsize), dtype, count)

    def length(self) -> int:
        """A sequence count or a string length (with its NUL): structural."""
        self.align(4)
        start = self.take(4)
        self.structural.append(range(start, self.pos))
        return int.from_bytes(self.data[start:self.pos], "little")

    def align(self, size: int) -> None:
        self.pos += -(self.pos - _CDR_HEADER) % size

    def take(self, size: int) -> int:
        start, self.pos = self.pos, self.pos + size
        if self.pos > len(self.data):
            raise ValueError("message shorter than its layout")
        return start


def fixed_layout(fielddefs: Mapping[str, Any], msgtype: str,
                 messages: Sequence[bytes]) -> tuple[CdrLayout, np.ndarray] | None:
    """The layout all messages share and them as an (n, size) uint8 array, or None if any
    differs from the first in size or structure."""
    layout = cdr_layout(fielddefs, msgtype, messages[0])
    if layout is None or any(len(data) != layout.size for data in messages):
        return None
    rows = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), layout.size)
    return (layout, rows) if layout.fits(rows) else None


# --- decoding the package's topics --------------------------------------------------------------

_STAMP = ("header", "stamp")


def _stamp(msg: Any) -> int:
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def _joint_index(names: Sequence[str]) -> int:
    return list(names).index(JOINT) if JOINT in names else 0


def load_run(path: str | os.PathLike[str], namespace: str = "/") -> dict[str, dict[str, Any]]:
    """The package's four topics as numpy arrays, by topic then by column; times are int64 ns.

    displacement: log_time, stamp, position; reference: log_time, stamp, position, velocity,
    acceleration (xm, xm', xm''); voltage_command: log_time, value; controller_state: log_time,
    stamp and one column per field name. Decoded with rosbags' Jazzy types, without rclpy.
    """
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    prefix = namespace.rstrip("/") + "/"
    received: dict[str, tuple[str, list[int], list[bytes]]] = {}
    for topic, msgtype, log_time, data in read_bag(path, [prefix + t for t in LOOP_TOPICS]):
        _, log_times, messages = received.setdefault(topic[len(prefix):], (msgtype, [], []))
        log_times.append(log_time)
        messages.append(data)
    return {name: decode_topic(typestore, name, *received[name]) if name in received else {}
            for name in LOOP_TOPICS}


def decode_topic(typestore: Any, name: str, msgtype: str, log_times: Sequence[int],
                 messages: Sequence[bytes]) -> dict[str, np.ndarray]:
    """One topic's columns (see load_run): all messages at once when they share one layout,
    else one by one (e.g. a recording in which the joint names change)."""
    fixed = fixed_layout(typestore.fielddefs, msgtype, messages)
    if fixed is None:
        return decode_each(typestore, name, msgtype, log_times, messages)
    layout, rows = fixed
    first = typestore.deserialize_cdr(messages[0], msgtype)  # its names are every message's
    columns: dict[str, np.ndarray] = {"log_time": np.asarray(log_times, dtype=np.int64)}
    if name != "voltage_command":
        seconds = layout.column(rows, (*_STAMP, "sec"))[:, 0].astype(np.int64)
        columns["stamp"] = seconds * 1_000_000_000 + layout.column(rows, (*_STAMP, "nanosec"))[:, 0]
    if name == "displacement":
        columns["position"] = layout.column(rows, ("position",))[:, _joint_index(first.name)]
    elif name == "reference":
        index = _joint_index(first.joint_names)
        for column, field in (("position", "positions"), ("velocity", "velocities"),
                              ("acceleration", "accelerations")):
            columns[column] = layout.column(rows, ("points", 0, field))[:, index]
    elif name == "voltage_command":
        columns["value"] = layout.column(rows, ("data",))[:, 0]
    else:
        positions = layout.column(rows, ("position",))
        columns.update({field: positions[:, i] for field, i in zip(first.name,
                                                                    range(positions.shape[1]))})
    return {key: np.ascontiguousarray(values) for key, values in columns.items()}


def decode_each(typestore: Any, name: str, msgtype: str, log_times: Sequence[int],
                messages: Sequence[bytes]) -> dict[str, np.ndarray]:
    """decode_topic by deserializing every message with rosbags: any layout, and the reference
    the vectorised path is tested against."""
    columns: dict[str, list] = {"log_time": list(log_times)}

    def add(**values: Any) -> None:
        for key, value in values.items():
            columns.setdefault(key, []).append(value)

    for data in messages:
        msg = typestore.deserialize_cdr(data, msgtype)
        if name == "displacement":
            add(stamp=_stamp(msg), position=msg.position[_joint_index(msg.name)])
        elif name == "reference":
            point, index = msg.points[0], _joint_index(msg.joint_names)
            add(stamp=_stamp(msg), position=point.positions[index],
                velocity=point.velocities[index], acceleration=point.accelerations[index])
        elif name == "voltage_command":
            add(value=msg.data)
        else:
            add(stamp=_stamp(msg), **dict(zip(msg.name, msg.position)))
    return {key: np.asarray(values, dtype=np.int64 if key in ("log_time", "stamp")
                            else np.float64) for key, values in columns.items()}
