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

Writing needs ``mcap`` and ``PyYAML``; reading and decoding need ``rosbags`` (and numpy).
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

import yaml
from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader
from mcap.writer import CompressionType, Writer

METADATA_FILE = "metadata.yaml"
BAG_VERSION = 9  # the rosbag2 metadata version of Jazzy
ROS_DISTRO = "jazzy"
SERIALIZATION = "cdr"
PACKAGE_TOPICS = ("displacement", "reference", "voltage_command", "controller_state")
JOINT = "stage"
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


# --- decoding the package's topics --------------------------------------------------------------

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
    import numpy as np
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    prefix = namespace.rstrip("/") + "/"
    columns: dict[str, dict[str, list]] = {name: {} for name in PACKAGE_TOPICS}

    def add(topic: str, **values: Any) -> None:
        for key, value in values.items():
            columns[topic].setdefault(key, []).append(value)

    for topic, msgtype, log_time, data in read_bag(path, [prefix + t for t in PACKAGE_TOPICS]):
        name = topic[len(prefix):]
        msg = typestore.deserialize_cdr(data, msgtype)
        if name == "displacement":
            add(name, log_time=log_time, stamp=_stamp(msg),
                position=msg.position[_joint_index(msg.name)])
        elif name == "reference":
            point, index = msg.points[0], _joint_index(msg.joint_names)
            add(name, log_time=log_time, stamp=_stamp(msg), position=point.positions[index],
                velocity=point.velocities[index], acceleration=point.accelerations[index])
        elif name == "voltage_command":
            add(name, log_time=log_time, value=msg.data)
        else:
            add(name, log_time=log_time, stamp=_stamp(msg), **dict(zip(msg.name, msg.position)))
    return {
        topic: {key: np.asarray(values, dtype=np.int64 if key in ("log_time", "stamp")
                                else np.float64) for key, values in table.items()}
        for topic, table in columns.items()}
