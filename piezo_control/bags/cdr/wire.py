"""The rules of plain CDR (XCDR1), as Fast DDS and Cyclone DDS send ROS 2 messages:

- a 4-byte encapsulation: 0x00 0x01 little-endian or 0x00 0x00 big-endian, two option bytes;
- each primitive aligned to its size, counted from the end of the encapsulation;
- a sequence is its uint32 element count, then the elements (the data of an empty sequence is
  not aligned); a string is its uint32 length with the NUL, its bytes and the NUL;
- builtin_interfaces Time and Duration: int32 sec, uint32 nanosec.
"""

from __future__ import annotations

import struct
from typing import Any

LITTLE_ENDIAN = b"\x00\x01"
BIG_ENDIAN = b"\x00\x00"
ENCAPSULATION = LITTLE_ENDIAN + b"\x00\x00"  # what the writers here send: no options
ORIGIN = len(ENCAPSULATION)  # alignment counts from the end of the encapsulation

# The ROS primitive types as struct formats; each is aligned to its size.
PRIMITIVES = {"bool": "?", "byte": "B", "char": "B", "int8": "b", "uint8": "B", "int16": "h",
              "uint16": "H", "int32": "i", "uint32": "I", "int64": "q", "uint64": "Q",
              "float32": "f", "float64": "d"}
SIZES = {fmt: struct.calcsize("<" + fmt) for fmt in PRIMITIVES.values()}  # format -> bytes
COUNT = PRIMITIVES["uint32"]  # a sequence's element count, a string's length with its NUL

# builtin_interfaces Time and Duration: two 4-byte fields, hence one aligned 8-byte block.
TIME_FIELDS = (("sec", PRIMITIVES["int32"]), ("nanosec", PRIMITIVES["uint32"]))
NS_PER_S = 1_000_000_000


class CdrError(ValueError):
    """Bytes that are no plain-CDR message of the expected type."""


def padding(position: int, size: int) -> int:
    """The bytes before a field of alignment ``size`` at ``position`` of a message.

    Parameters
    ----------
    position : int
        The field's would-be offset in the message [bytes], encapsulation included.
    size : int
        Its alignment [bytes].

    Returns
    -------
    int
        The padding [bytes].
    """
    return -(position - ORIGIN) % size


def time_ns(sec: Any, nanosec: Any) -> Any:
    """A Time's (or Duration's) fields as ns; numbers or numpy arrays.

    Parameters
    ----------
    sec : int or numpy.ndarray
        [s].
    nanosec : int or numpy.ndarray
        [ns].

    Returns
    -------
    int or numpy.ndarray
        [ns].
    """
    return sec * NS_PER_S + nanosec


def time_fields(ns: Any) -> tuple[Any, Any]:
    """ns as a Time's (sec, nanosec); numbers or numpy arrays.

    Parameters
    ----------
    ns : int or numpy.ndarray
        [ns].

    Returns
    -------
    sec, nanosec : int or numpy.ndarray
        [s] and [ns], nanosec in [0, 1e9).
    """
    return divmod(ns, NS_PER_S)
