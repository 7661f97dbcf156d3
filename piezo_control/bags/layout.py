"""Fixed-layout messages: the numbers of many CDR messages of one type at once, as numpy.

Messages of a type whose strings and sequence lengths do not change (the package's own: one
joint, the same field names) have their numbers at the same offsets, so a topic of them is an
(n, size) uint8 array whose fields are column slices. ``cdr_layout`` finds the offsets by walking
one message with ``cdr.Cursor``, the rules the per-message parsers follow.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from piezo_control.bags import cdr

FieldPath = tuple[str | int, ...]  # attributes and sequence indices: ("points", 0, "positions")
_FINAL_PADDING = 3  # the most bytes a message may carry after its last field (rosbags' limit)


@dataclass(frozen=True, eq=False)
class CdrLayout:
    """Where the numbers of a little-endian CDR message lie, and the bytes that put them there:
    the encapsulation, every sequence count and every string. Messages of its type with its size
    and its structural bytes have their numbers at its offsets.

    Parameters
    ----------
    size : int
        The messages' length [bytes].
    numbers : dict of FieldPath to (int, numpy.dtype, int)
        Each numeric field's offset [bytes], type and count.
    structure : numpy.ndarray
        The indices of the structural bytes.
    structure_bytes : numpy.ndarray
        Their values in the message the layout was taken from.
    """

    size: int
    numbers: dict[FieldPath, tuple[int, np.dtype, int]]  # path -> offset, dtype, count
    structure: np.ndarray  # the indices of the structural bytes
    structure_bytes: np.ndarray  # their values in the message the layout was taken from

    def column(self, rows: np.ndarray, path: FieldPath) -> np.ndarray:
        """The field of every row, as an (n, count) array of the field's type in native order.

        Parameters
        ----------
        rows : numpy.ndarray
            (n, size) uint8: n messages of this layout.
        path : FieldPath
            The field, e.g. ``("position",)``.

        Returns
        -------
        numpy.ndarray
        """
        offset, dtype, count = self.numbers[path]
        raw = np.ascontiguousarray(rows[:, offset:offset + count * dtype.itemsize])
        return raw.view(dtype).astype(dtype.newbyteorder("="))

    def time(self, rows: np.ndarray, path: FieldPath) -> np.ndarray:
        """The Time (or Duration) at ``path`` of every row, as int64 ns.

        Parameters
        ----------
        rows : numpy.ndarray
            (n, size) uint8: n messages of this layout.
        path : FieldPath
            The Time, e.g. ``("header", "stamp")``.

        Returns
        -------
        numpy.ndarray of int64
            [ns].
        """
        sec, nanosec = (self.column(rows, (*path, name))[:, 0] for name, _ in cdr.TIME_FIELDS)
        return cdr.time_ns(sec.astype(np.int64), nanosec)

    def fill(self, rows: np.ndarray, path: FieldPath, values: Any) -> None:
        """Write values (n numbers, or n rows of count) into the field of every row.

        Parameters
        ----------
        rows : numpy.ndarray
            (n, size) uint8, written in place.
        path : FieldPath
            The field.
        values : array_like
            n numbers, or (n, count), in the field's units.
        """
        offset, dtype, count = self.numbers[path]
        data = np.ascontiguousarray(values, dtype=dtype).reshape(len(rows), count)
        rows[:, offset:offset + count * dtype.itemsize] = data.view(np.uint8)

    def fits(self, rows: np.ndarray) -> bool:
        """Whether all rows (messages of this size) have this layout's structural bytes."""
        return bool(np.all(rows[:, self.structure] == self.structure_bytes))


def time_values(path: FieldPath, ns: np.ndarray) -> dict[FieldPath, np.ndarray]:
    """The fields of the Time (or Duration) at ``path`` holding ``ns``, for ``CdrLayout.fill``.

    Parameters
    ----------
    path : FieldPath
        The Time, e.g. ``("header", "stamp")``.
    ns : numpy.ndarray
        The times [ns].

    Returns
    -------
    dict of FieldPath to numpy.ndarray
        Its sec [s] and nanosec [ns] fields.
    """
    return {(*path, name): values for (name, _), values in zip(cdr.TIME_FIELDS,
                                                                cdr.time_fields(ns))}


def cdr_layout(fielddefs: Mapping[str, Any], msgtype: str, data: bytes) -> CdrLayout | None:
    """The layout of one message of msgtype (fielddefs as rosbags' Typestore.fielddefs), or None
    if it is no little-endian CDR rosbags would read whole, or has a part without one layout.

    Parameters
    ----------
    fielddefs : mapping
        rosbags' Typestore.fielddefs.
    msgtype : str
        'pkg/msg/Name'.
    data : bytes
        One serialized message.

    Returns
    -------
    CdrLayout or None
    """
    if data[:len(cdr.LITTLE_ENDIAN)] != cdr.LITTLE_ENDIAN:
        return None
    walker = _LayoutWalker(fielddefs, data)
    try:
        walker.message(msgtype, ())
    except (KeyError, ValueError):  # an unknown type or field kind, or a truncated message
        return None
    if len(data) - walker.pos > _FINAL_PADDING:  # rosbags refuses trailing bytes
        return None
    structure = np.fromiter((i for part in walker.structural for i in part), dtype=np.intp)
    return CdrLayout(len(data), walker.numbers, structure,
                     np.frombuffer(data, np.uint8)[structure])


class _LayoutWalker(cdr.Cursor):
    """Steps through a message field by field as rosbags' types describe it, noting where each
    number lies and which bytes (counts, string lengths and texts) give it that place."""

    def __init__(self, fielddefs: Mapping[str, Any], data: bytes) -> None:
        super().__init__(data)
        self.fielddefs = fielddefs
        self.numbers: dict[FieldPath, tuple[int, np.dtype, int]] = {}
        self.structural: list[range] = [range(len(cdr.LITTLE_ENDIAN))]

    def count(self) -> int:
        """A sequence count or a string length: structural."""
        value = super().count()
        self.structural.append(range(self.pos - cdr.SIZES[cdr.COUNT], self.pos))
        return value

    def message(self, msgtype: str, path: FieldPath) -> None:
        for name, description in self.fielddefs[msgtype][1]:
            self.field(description, (*path, name))

    def field(self, description: tuple[int, Any], path: FieldPath) -> None:
        from rosbags.interfaces import Nodetype

        kind, detail = description
        if kind == Nodetype.NAME:
            self.message(detail, path)
        elif kind == Nodetype.BASE and detail[0] == "string":
            self.structural.append(range(*self.string_span()))
        elif kind == Nodetype.BASE:
            self.numbers_at(path, detail[0], 1)
        elif kind == Nodetype.SEQUENCE:
            count = self.count()
            element, _bound = detail
            if element[0] == Nodetype.BASE and element[1][0] in cdr.PRIMITIVES:
                self.numbers_at(path, element[1][0], count)
            else:
                for index in range(count):
                    self.field(element, (*path, index))
        else:  # fixed-size arrays: none in the package's types, so left to rosbags
            raise ValueError(f"no fixed layout for node type {kind}")

    def numbers_at(self, path: FieldPath, type_name: str, count: int) -> None:
        fmt = cdr.PRIMITIVES[type_name]
        self.numbers[path] = (self.array(fmt, count), np.dtype(self.order + fmt), count)


def fixed_layout(fielddefs: Mapping[str, Any], msgtype: str,
                 messages: Sequence[bytes]) -> tuple[CdrLayout, np.ndarray] | None:
    """The layout all messages share and them as an (n, size) uint8 array, or None if any
    differs from the first in size or structure.

    Parameters
    ----------
    fielddefs : mapping
        rosbags' Typestore.fielddefs.
    msgtype : str
        'pkg/msg/Name'.
    messages : sequence of bytes
        Serialized messages of that type, at least one.

    Returns
    -------
    (CdrLayout, numpy.ndarray) or None
    """
    layout = cdr_layout(fielddefs, msgtype, messages[0])
    if layout is None or any(len(data) != layout.size for data in messages):
        return None
    rows = np.frombuffer(b"".join(messages), np.uint8).reshape(len(messages), layout.size)
    return (layout, rows) if layout.fits(rows) else None
