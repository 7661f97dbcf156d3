"""Reading bags without rclpy: their messages as CDR bytes (``read_bag``), and the loop's topics
as numpy columns (``load_run``).

Reads our bags, ``ros2 bag record``'s (MCAP or sqlite3 storage) and those of a killed writer.
A topic whose messages share one layout (``bags.layout``), as the package's own do, is decoded
all at once; any other message by message with rosbags' Jazzy types.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path
from typing import Any

import numpy as np
from mcap.records import Channel, Schema

from piezo_control.bags import cdr
from piezo_control.bags.layout import fixed_layout
from piezo_control.bags.repair import intact_records, unfinished_mcap
from piezo_control.params.interface import (
    DISPLACEMENT,
    JOINT,
    LOOP_TOPICS,
    REFERENCE,
    VOLTAGE_COMMAND,
)

_STAMP = ("header", "stamp")
_REFERENCE_COLUMNS = (("position", "positions"), ("velocity", "velocities"),
                      ("acceleration", "accelerations"))  # column, field of the point


def read_bag(path: str | os.PathLike[str],
             topics: Iterable[str] | None = None) -> Iterator[tuple[str, str, int, bytes]]:
    """(topic, msgtype, log_time_ns, CDR bytes) in log-time order, from a bag directory (MCAP or
    sqlite3 storage, ours or ``ros2 bag record``'s) or a single .mcap/.db3 file.

    Parameters
    ----------
    path : str or os.PathLike
        A bag directory, or a single .mcap/.db3 file.
    topics : iterable of str or None, optional
        The topics wanted (absolute names); None: all.

    Yields
    ------
    topic : str
        Its absolute name.
    msgtype : str
        'pkg/msg/Name'.
    log_time_ns : int
        [ns].
    data : bytes
        The serialized message.

    Raises
    ------
    FileNotFoundError
        No such path, or a directory without metadata.yaml.
    ValueError
        rosbags cannot read it.
    """
    from rosbags.rosbag2 import Reader, ReaderError

    path = Path(path)
    if not path.exists():
        raise FileNotFoundError(f"{path}: no such bag (a bag directory or .mcap/.db3 file)")
    wanted = None if topics is None else set(topics)
    unfinished = unfinished_mcap(path)
    if unfinished is not None:  # left by a killed writer: read its intact records in file order
        yield from _scan(unfinished, wanted)
        return
    if path.is_dir() and not (path / "metadata.yaml").is_file():
        raise FileNotFoundError(f"{path}: not a bag: it has no metadata.yaml")
    try:
        reader = Reader(path)
        reader.open()
    except ReaderError as error:
        raise ValueError(f"{path}: not a readable bag: {str(error).splitlines()[0]}") from None
    try:
        connections = [c for c in reader.connections if wanted is None or c.topic in wanted]
        for connection, log_time, data in reader.messages(connections=connections):
            yield connection.topic, connection.msgtype, log_time, bytes(data)
    finally:
        reader.close()


def _scan(file: Path, wanted: set[str] | None) -> Iterator[tuple[str, str, int, bytes]]:
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    for record in intact_records(file):
        if isinstance(record, Schema):
            schemas[record.id] = record.name
        elif isinstance(record, Channel):
            channels[record.id] = (record.topic, schemas[record.schema_id])
        elif wanted is None or channels[record.channel_id][0] in wanted:
            topic, msgtype = channels[record.channel_id]
            yield topic, msgtype, record.log_time, record.data


def _joint_index(names: Sequence[str], joint: str) -> int:
    return list(names).index(joint) if joint in names else 0


def load_run(path: str | os.PathLike[str], namespace: str = "/",
             joint: str = JOINT) -> dict[str, dict[str, Any]]:
    """The loop's four topics as numpy arrays, by topic then by column; times are int64 ns.

    displacement: log_time, stamp, position, and effort where every message has one per joint
    (the plant's: the command held over the step that ended at the sample); reference:
    log_time, stamp, position, velocity, acceleration (xm, xm', xm''); voltage_command:
    log_time, value; controller_state: log_time, stamp and one column per field name.
    Positions are ``joint``'s (the first joint's if it has none). Decoded with rosbags' Jazzy
    types, without rclpy.

    Parameters
    ----------
    path : str or os.PathLike
        A bag directory, or a single .mcap/.db3 file.
    namespace : str, optional
        The loop's namespace; ``/`` by default.
    joint : str, optional
        The joint read; JOINT by default.

    Returns
    -------
    dict of str to dict of str to numpy.ndarray
        By topic (relative name), then by column; {} for a topic not in the bag. Positions
        [m], velocities [m/s], accelerations [m/s^2], commands and efforts [V].
    """
    from rosbags.typesys import Stores, get_typestore

    typestore = get_typestore(Stores.ROS2_JAZZY)
    prefix = namespace.rstrip("/") + "/"
    received: dict[str, tuple[str, list[int], list[bytes]]] = {}
    for topic, msgtype, log_time, data in read_bag(path, [prefix + t for t in LOOP_TOPICS]):
        _, log_times, messages = received.setdefault(topic[len(prefix):], (msgtype, [], []))
        log_times.append(log_time)
        messages.append(data)
    return {name: decode_topic(typestore, name, *received[name], joint=joint)
            if name in received else {} for name in LOOP_TOPICS}


def decode_topic(typestore: Any, name: str, msgtype: str, log_times: Sequence[int],
                 messages: Sequence[bytes], joint: str = JOINT) -> dict[str, np.ndarray]:
    """One topic's columns (see load_run): all messages at once when they share one layout,
    else one by one (e.g. a recording in which the joint names change).

    Parameters
    ----------
    typestore : rosbags Typestore
        Jazzy's.
    name : str
        The topic's relative name, one of LOOP_TOPICS.
    msgtype : str
        'pkg/msg/Name'.
    log_times : sequence of int
        Each message's log time [ns].
    messages : sequence of bytes
        The serialized messages.
    joint : str, optional
        The joint read; JOINT by default.

    Returns
    -------
    dict of str to numpy.ndarray
        The columns (see load_run).
    """
    fixed = fixed_layout(typestore.fielddefs, msgtype, messages)
    if fixed is None:
        return decode_each(typestore, name, msgtype, log_times, messages, joint)
    layout, rows = fixed
    first = typestore.deserialize_cdr(messages[0], msgtype)  # its names are every message's
    columns: dict[str, np.ndarray] = {"log_time": np.asarray(log_times, dtype=np.int64)}
    if name != VOLTAGE_COMMAND:
        columns["stamp"] = layout.time(rows, _STAMP)
    if name == DISPLACEMENT:
        index = _joint_index(first.name, joint)
        columns["position"] = layout.column(rows, ("position",))[:, index]
        if len(first.effort) == len(first.name):
            columns["effort"] = layout.column(rows, ("effort",))[:, index]
    elif name == REFERENCE:
        index = _joint_index(first.joint_names, joint)
        for column, field in _REFERENCE_COLUMNS:
            columns[column] = layout.column(rows, ("points", 0, field))[:, index]
    elif name == VOLTAGE_COMMAND:
        columns["value"] = layout.column(rows, ("data",))[:, 0]
    else:
        positions = layout.column(rows, ("position",))
        columns.update({field: positions[:, i] for field, i in zip(first.name,
                                                                    range(positions.shape[1]))})
    return {key: np.ascontiguousarray(values) for key, values in columns.items()}


def decode_each(typestore: Any, name: str, msgtype: str, log_times: Sequence[int],
                messages: Sequence[bytes], joint: str = JOINT) -> dict[str, np.ndarray]:
    """decode_topic by deserializing every message with rosbags: any layout, and the reference
    the vectorised path is tested against. Takes and gives what decode_topic does."""
    columns: dict[str, list] = {"log_time": list(log_times)}

    def add(**values: Any) -> None:
        for key, value in values.items():
            columns.setdefault(key, []).append(value)

    for data in messages:
        msg = typestore.deserialize_cdr(data, msgtype)
        if name == VOLTAGE_COMMAND:
            add(value=msg.data)
            continue
        stamp = cdr.time_ns(int(msg.header.stamp.sec), int(msg.header.stamp.nanosec))
        if name == DISPLACEMENT:
            index = _joint_index(msg.name, joint)
            has_effort = len(msg.effort) == len(msg.name)
            add(stamp=stamp, position=msg.position[index],
                effort=msg.effort[index] if has_effort else math.nan)
        elif name == REFERENCE:
            point, index = msg.points[0], _joint_index(msg.joint_names, joint)
            add(stamp=stamp, **{column: getattr(point, field)[index]
                                for column, field in _REFERENCE_COLUMNS})
        else:
            add(stamp=stamp, **dict(zip(msg.name, msg.position)))
    tables = {key: np.asarray(values, dtype=np.int64 if key in ("log_time", "stamp")
                              else np.float64) for key, values in columns.items()}
    if "effort" in tables and np.isnan(tables["effort"]).all():
        del tables["effort"]  # a plant that gives none
    return tables
