"""CDR, the wire format of ROS 2 messages, without rclpy: its rules, written once, and the loop's
messages packed and parsed by them.

Plain CDR (XCDR1), as Fast DDS and Cyclone DDS send ROS 2 messages:

- a 4-byte encapsulation: 0x00 0x01 little-endian or 0x00 0x00 big-endian, two option bytes;
- each primitive aligned to its size, counted from the end of the encapsulation;
- a sequence is its uint32 element count, then the elements (the data of an empty sequence is
  not aligned); a string is its uint32 length with the NUL, its bytes and the NUL;
- builtin_interfaces Time and Duration: int32 sec, uint32 nanosec.

``Cursor`` reads a message by these rules: the ``parse_*`` functions read the loop's messages
with it, and ``bags.layout`` walks a message of any type with it to decode whole topics at once.
``_Template`` writes by the same rules: the ``*Writer`` classes lay a message out once, then pack
each sample's numbers with its fixed bytes (names, counts, padding) in one struct call.

The nodes take the per-sample topics raw and publish them as bytes, as rclpy's conversion to
Python objects and back was most of their work at 1 kHz (docs/performance.md). A message these
parsers cannot read (another encapsulation, say from another DDS vendor) is left to rclpy's
deserializer by the caller; one that neither reads is malformed. No rclpy here: the codec is
tested against it.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

LITTLE_ENDIAN = b"\x00\x01"
BIG_ENDIAN = b"\x00\x00"
BYTE_ORDERS = {LITTLE_ENDIAN: "<", BIG_ENDIAN: ">"}  # the struct prefix of each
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
_TIME_FORMAT = "".join(fmt for _, fmt in TIME_FIELDS)
_TIME = struct.Struct("<" + _TIME_FORMAT)  # as the writers here send it
_TIME_ALIGN = SIZES[TIME_FIELDS[0][1]]
# a count and a Time, read in each byte order
_ORDERED = {order: (struct.Struct(order + COUNT), struct.Struct(order + _TIME_FORMAT))
            for order in BYTE_ORDERS.values()}
NS_PER_S = 1_000_000_000

_FLOAT64 = struct.Struct("<4sd")  # std_msgs/Float64: its data follows the encapsulation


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


class Cursor:
    """A read position in one message, moved by the rules above; CdrError where the bytes break
    them.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Raises
    ------
    CdrError
        The bytes do not start with a plain-CDR encapsulation (of either byte order).
    """

    __slots__ = ("_count", "_time", "data", "order", "pos")

    def __init__(self, data: bytes) -> None:
        order = BYTE_ORDERS.get(bytes(data[:len(LITTLE_ENDIAN)]))
        if order is None or len(data) < ORIGIN:
            raise CdrError(f"not plain CDR (encapsulation {bytes(data[:2]).hex() or 'missing'})")
        self.data, self.order, self.pos = data, order, ORIGIN
        self._count, self._time = _ORDERED[order]

    def take(self, size: int, align: int) -> int:
        """Step over ``size`` bytes aligned to ``align`` (no padding before none, as before the
        data of an empty sequence); where they start.

        Parameters
        ----------
        size, align : int
            [bytes].

        Returns
        -------
        int
            Their offset in the message.

        Raises
        ------
        CdrError
            The message ends inside them.
        """
        if size:
            self.pos += padding(self.pos, align)
        start = self.pos
        if start + size > len(self.data):
            raise CdrError(f"message ends inside a field at byte {start}")
        self.pos = start + size
        return start

    def array(self, fmt: str, n: int) -> int:
        """Step over n primitives of struct format ``fmt``; where they start (an offset)."""
        size = SIZES[fmt]
        return self.take(n * size, size)

    def read(self, fmt: str, n: int = 1) -> tuple:
        """The next n primitives of struct format ``fmt`` (a value of PRIMITIVES), as a tuple."""
        return struct.unpack_from(f"{self.order}{n}{fmt}", self.data, self.array(fmt, n))

    def count(self) -> int:
        """A sequence's element count or a string's length (with its NUL)."""
        return self._count.unpack_from(self.data, self.take(self._count.size, self._count.size))[0]

    def sequence(self, fmt: str) -> tuple:
        """A sequence of primitives of format ``fmt``, as a tuple."""
        return self.read(fmt, self.count())

    def string_span(self) -> tuple[int, int]:
        """Step over a string; where its bytes (with the NUL) start and end (offsets)."""
        length = self.count()
        if length == 0:  # not even the NUL
            raise CdrError(f"string of length 0 at byte {self.pos}")
        return self.take(length, 1), self.pos

    def string(self) -> str:
        """A string; CdrError if it is not UTF-8 or has no NUL."""
        start, end = self.string_span()
        try:
            return bytes(self.data[start:end - 1]).decode()
        except UnicodeDecodeError as error:
            raise CdrError(f"string at byte {start} is not UTF-8: {error}") from None

    def strings(self) -> list[str]:
        """A sequence of strings."""
        return [self.string() for _ in range(self.count())]

    def time(self) -> int:
        """A builtin_interfaces Time or Duration, in ns."""
        return time_ns(*self._time.unpack_from(self.data, self.take(_TIME.size, _TIME_ALIGN)))


def parse_float64(data: bytes) -> float:
    """std_msgs/Float64: its data.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    float
        Its data (a command [V] on voltage_command).

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    return Cursor(data).read(PRIMITIVES["float64"])[0]


def parse_stamp(data: bytes) -> int:
    """A message that starts with a std_msgs/Header: its stamp in ns.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    int
        [ns].

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    return Cursor(data).time()


def parse_clock(data: bytes) -> int:
    """rosgraph_msgs/Clock: its time in ns.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    int
        [ns].

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    return Cursor(data).time()


def parse_joint_state(data: bytes) -> tuple[int, list[str], tuple[float, ...]]:
    """sensor_msgs/JointState: (header stamp in ns, name, position); velocity and effort are
    left unread.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    stamp : int
        [ns].
    name : list of str
        The joints.
    position : tuple of float
        Their positions ([m] for the loop's joints).

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    cursor = Cursor(data)
    stamp = cursor.time()
    cursor.string_span()  # frame_id
    return stamp, cursor.strings(), cursor.sequence(PRIMITIVES["float64"])


def parse_trajectory_point(data: bytes) -> tuple[int, list[str], tuple[tuple[float, ...], ...]]:
    """trajectory_msgs/JointTrajectory: (header stamp in ns, joint_names, (positions, velocities,
    accelerations) of its first point); () when it has no point.

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    stamp : int
        [ns].
    joint_names : list of str
        The joints.
    point : tuple of 3 tuples of float, or ()
        Positions [m], velocities [m/s] and accelerations [m/s^2] of the first point.

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    cursor = Cursor(data)
    stamp = cursor.time()
    cursor.string_span()  # frame_id
    names = cursor.strings()
    if cursor.count() == 0:
        return stamp, names, ()
    float64 = PRIMITIVES["float64"]
    return stamp, names, tuple(cursor.sequence(float64) for _ in range(3))


def parse_command_forecast(data: bytes) -> tuple[int, list[str], list[int], list[float]]:
    """trajectory_msgs/JointTrajectory as a command forecast (eq. (P1)): (header stamp in ns,
    joint_names, each point's time_from_start in ns, each point's first effort [V]).

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.

    Returns
    -------
    stamp : int
        [ns].
    joint_names : list of str
        The joints.
    offsets : list of int
        Each point's time_from_start [ns].
    commands : list of float
        Each point's first effort [V].

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type, or a point has no effort.
    """
    cursor = Cursor(data)
    stamp = cursor.time()
    cursor.string_span()  # frame_id
    names = cursor.strings()
    float64 = PRIMITIVES["float64"]
    offsets, commands = [], []
    for _ in range(cursor.count()):
        for _ in range(3):  # positions, velocities, accelerations
            cursor.sequence(float64)
        effort = cursor.sequence(float64)
        if not effort:
            raise CdrError(f"a forecast point without effort at byte {cursor.pos}")
        commands.append(effort[0])
        offsets.append(cursor.time())
    return stamp, names, offsets, commands


def pack_float64(value: float) -> bytes:
    """std_msgs/Float64 of ``value`` (a command [V]), little-endian plain CDR."""
    return _FLOAT64.pack(ENCAPSULATION, value)


class _Template:
    """A little-endian message built field by field; numbers get room to be written later."""

    def __init__(self) -> None:
        self.buffer = bytearray(ENCAPSULATION)
        self.fields: list[tuple[int, str]] = []  # the numbers' (offset, struct format)

    def room(self, size: int, align: int) -> int:
        """Room for ``size`` bytes aligned as ``Cursor.take`` steps over them; its offset."""
        if size:
            self.buffer += bytes(padding(len(self.buffer), align))
        offset = len(self.buffer)
        self.buffer += bytes(size)
        return offset

    def count(self, n: int) -> None:
        struct.pack_into("<" + COUNT, self.buffer, self.room(SIZES[COUNT], SIZES[COUNT]), n)

    def string(self, text: str) -> None:
        encoded = text.encode() + b"\x00"
        self.count(len(encoded))
        self.buffer += encoded

    def strings(self, texts: Sequence[str]) -> None:
        self.count(len(texts))
        for text in texts:
            self.string(text)

    def sequence(self, fmt: str, n: int) -> None:
        """A sequence of n primitives of format ``fmt``, written later."""
        self.count(n)
        size = SIZES[fmt]
        self.fields.append((self.room(n * size, size), f"{n}{fmt}"))

    def time(self) -> None:
        """A Time or Duration, written later."""
        self.fields.append((self.room(_TIME.size, _TIME_ALIGN), _TIME_FORMAT))

    def packer(self) -> tuple[struct.Struct, list[bytes]]:
        """The whole message as one struct: the fixed bytes before, between and after the
        numbers are ``s`` fields, given back to pack with the numbers between them."""
        fmt, fixed, position = "<", [], 0
        for offset, numbers in self.fields:
            fixed.append(bytes(self.buffer[position:offset]))
            fmt += f"{offset - position}s{numbers}"
            position = offset + struct.calcsize("<" + numbers)
        fixed.append(bytes(self.buffer[position:]))
        return struct.Struct(f"{fmt}{len(self.buffer) - position}s"), fixed


class JointStateWriter:
    """sensor_msgs/JointState of fixed ``names`` and frame_id, one position per name, no
    velocity, ``efforts`` effort values (0: none): ``pack(stamp_ns, positions, efforts)``.

    Parameters
    ----------
    names : sequence of str
        The joints, one position each.
    frame_id : str, optional
        The header's; '' by default.
    efforts : int, optional
        Effort values a message; 0 (none) by default.
    """

    def __init__(self, names: Sequence[str], frame_id: str = "", efforts: int = 0) -> None:
        template = _Template()
        template.time()
        template.string(frame_id)
        template.strings(names)
        template.sequence(PRIMITIVES["float64"], len(names))
        template.count(0)  # velocity
        if efforts:
            template.sequence(PRIMITIVES["float64"], efforts)
        else:
            template.count(0)
        self._struct, self._fixed = template.packer()

    def pack(self, stamp_ns: int, positions: Sequence[float],
             efforts: Sequence[float] = ()) -> bytes:
        """One message: the stamp [ns], a position a joint [m], ``efforts`` efforts [V]."""
        head, names, *between, tail = self._fixed
        return self._struct.pack(head, *time_fields(stamp_ns), names, *positions, *between,
                                 *efforts, tail)


class TrajectoryPointWriter:
    """trajectory_msgs/JointTrajectory of fixed ``names`` with one point of positions,
    velocities and accelerations (no effort): ``pack(stamp_ns, p, v, a, time_from_start_ns)``.

    Parameters
    ----------
    names : sequence of str
        The joints.
    frame_id : str, optional
        The header's; '' by default.
    """

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        template = _Template()
        template.time()
        template.string(frame_id)
        template.strings(names)
        template.count(1)  # points
        for _ in range(3):  # positions, velocities, accelerations
            template.sequence(PRIMITIVES["float64"], len(names))
        template.count(0)  # effort
        template.time()  # time_from_start
        self._struct, self._fixed = template.packer()

    def pack(self, stamp_ns: int, positions: Sequence[float], velocities: Sequence[float],
             accelerations: Sequence[float], time_from_start_ns: int) -> bytes:
        """One message: the stamp [ns], a joint's xm [m], xm' [m/s], xm'' [m/s^2] each, and
        the point's time_from_start [ns]."""
        head, names, between, before, effort, tail = self._fixed
        return self._struct.pack(head, *time_fields(stamp_ns), names, *positions, between,
                                 *velocities, before, *accelerations, effort,
                                 *time_fields(time_from_start_ns), tail)


class CommandForecastWriter:
    """trajectory_msgs/JointTrajectory of fixed ``names`` (one joint) with ``count`` points, each
    only an effort (the predicted command [V]) and its time_from_start:
    ``pack(stamp_ns, offsets_ns, commands)`` (eq. (P1)).

    Parameters
    ----------
    names : sequence of str
        The joint.
    count : int
        The points a message.
    """

    def __init__(self, names: Sequence[str], count: int) -> None:
        template = _Template()
        template.time()
        template.string("")
        template.strings(names)
        template.count(count)  # points
        for _ in range(count):
            for _ in range(3):  # positions, velocities, accelerations
                template.count(0)
            template.sequence(PRIMITIVES["float64"], 1)  # effort
            template.time()  # time_from_start
        self._struct, self._fixed = template.packer()

    def pack(self, stamp_ns: int, offsets_ns: Sequence[int], commands: Sequence[float]) -> bytes:
        """One message: the stamp [ns], each point's time after it [ns] and command [V]."""
        head, *between, tail = self._fixed  # before each effort and each time_from_start
        values: list[Any] = [head, *time_fields(stamp_ns)]
        for j, (offset, command) in enumerate(zip(offsets_ns, commands)):
            values += [between[2 * j], command, between[2 * j + 1], *time_fields(offset)]
        return self._struct.pack(*values, tail)
