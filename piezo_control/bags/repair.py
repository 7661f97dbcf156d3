"""Bags left by a killed writer (see ``bags.writer``): recognised by their MCAP file's missing
footer, read as far as their records are intact, and rebuilt complete by ``repair``."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path

from mcap.exceptions import McapError
from mcap.records import Channel, Message, Schema
from mcap.stream_reader import StreamReader

from piezo_control.bags.writer import METADATA_FILE, BagWriter

_MCAP_MAGIC = b"\x89MCAP0\r\n"  # an MCAP file's first and last bytes


def is_complete(file: Path) -> bool:
    """Whether an MCAP file ends with its footer's magic (i.e. was closed).

    Parameters
    ----------
    file : pathlib.Path
        The .mcap file.

    Returns
    -------
    bool
    """
    with open(file, "rb") as stream:
        stream.seek(0, os.SEEK_END)
        if stream.tell() < 2 * len(_MCAP_MAGIC):
            return False
        stream.seek(-len(_MCAP_MAGIC), os.SEEK_END)
        return stream.read() == _MCAP_MAGIC


def unfinished_mcap(path: Path) -> Path | None:
    """The MCAP file of a bag directory (or the file itself) if it lacks its footer.

    Parameters
    ----------
    path : pathlib.Path
        A bag directory or a file.

    Returns
    -------
    pathlib.Path or None
        The one .mcap file without its footer; None otherwise.
    """
    files = sorted(path.glob("*.mcap")) if path.is_dir() else [path]
    if len(files) == 1 and files[0].suffix == ".mcap" and not is_complete(files[0]):
        return files[0]
    return None


def intact_records(file: Path) -> Iterator[Schema | Channel | Message]:
    """Schemas, channels and messages of an MCAP file, up to where a killed writer stopped.

    Parameters
    ----------
    file : pathlib.Path
        The .mcap file.

    Yields
    ------
    Schema, Channel or Message
        mcap's records, in file order.
    """
    with open(file, "rb") as stream:
        try:
            for record in StreamReader(stream, skip_magic=False).records:
                if isinstance(record, (Schema, Channel, Message)):
                    yield record
        except (McapError, EOFError, ValueError, OSError, KeyError):
            return  # a truncated last record: everything before it was yielded


def repair(path: str | os.PathLike[str]) -> dict[str, int]:
    """Rebuild a bag left by a killed writer: a complete MCAP file holding the intact messages,
    and metadata.yaml counting them. Returns the message count per topic.

    Parameters
    ----------
    path : str or os.PathLike
        The bag directory.

    Returns
    -------
    dict of str to int
        Messages kept, by topic.

    Raises
    ------
    FileNotFoundError
        The directory does not hold exactly one .mcap file.
    """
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
        for record in intact_records(source):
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
