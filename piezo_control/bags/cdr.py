"""The per-sample messages as CDR bytes: packed and parsed here, not converted by rclpy.

rclpy turns a received message into Python objects field by field, and a published one back:
delivering a sensor_msgs/JointState took 61 us here, 21 us taken raw, a
trajectory_msgs/JointTrajectory 78 against 23 us. At 1 kHz, on the path from a sample to its
command, that is most of the nodes' work. So the nodes publish the per-sample topics from
``*Writer`` templates (the message's bytes built once, the numbers written in place) and take
them raw, parsed by the ``parse_*`` functions. A message these cannot read (another
encapsulation than plain CDR, say from another DDS vendor) is left to rclpy's deserializer by the
caller; one that neither reads is malformed. No rclpy here: the codec is tested against it.

Plain CDR (XCDR1), as Fast DDS and Cyclone DDS send ROS 2 messages: a 4-byte encapsulation
(0x00 0x01 little-endian, 0x00 0x00 big-endian, two option bytes), then the fields, each number
aligned to its size and each string length or sequence count to 4, relative to the end of the
encapsulation; a string is its length with the NUL, its bytes and the NUL.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

ENCAPSULATION = b"\x00\x01\x00\x00"  # plain CDR, little-endian, no options
_ORDERS = {b"\x00\x01": "<", b"\x00\x00": ">"}
_ORIGIN = 4  # alignment counts from the end of the encapsulation
_NS = 1_000_000_000
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time or Duration: sec, nanosec
FLOAT64 = struct.Struct("<4sd")  # std_msgs/Float64 behind its encapsulation


class CdrError(ValueError):
    """Bytes that are no plain-CDR message of the expected type."""


class _Reader:
    __slots__ = ("data", "order", "pos")

    def __init__(self, data: bytes) -> None:
        order = _ORDERS.get(bytes(data[:2]))
        if order is None or len(data) < _ORIGIN:
            raise CdrError(f"not plain CDR (encapsulation {bytes(data[:2]).hex() or 'missing'})")
        self.data, self.order, self.pos = data, order, _ORIGIN

    def _unpack(self, fmt: str, size: int, align: int) -> tuple:
        self.pos += -(self.pos - _ORIGIN) % align
        try:
            values = struct.unpack_from(self.order + fmt, self.data, self.pos)
        except struct.error:
            raise CdrError(f"message ends inside a field at byte {self.pos}") from None
        self.pos += size
        return values

    def count(self) -> int:
        return self._unpack("I", 4, 4)[0]

    def stamp_ns(self) -> int:
        sec, nanosec = self._unpack("iI", 8, 4)
        return sec * _NS + nanosec

    def string(self) -> str:
        length = self.count()  # with the NUL
        end = self.pos + length
        if length == 0 or end > len(self.data):
            raise CdrError(f"string of length {length} at byte {self.pos} does not fit")
        try:
            text = bytes(self.data[self.pos:end - 1]).decode()
        except UnicodeDecodeError as error:
            raise CdrError(f"string at byte {self.pos} is not UTF-8: {error}") from None
        self.pos = end
        return text

    def strings(self) -> list[str]:
        return [self.string() for _ in range(self.count())]

    def doubles(self) -> tuple[float, ...]:
        n = self.count()
        if n == 0:  # an empty sequence's data is not aligned
            return ()
        if 8 * n > len(self.data) - self.pos:
            raise CdrError(f"sequence of {n} float64 at byte {self.pos} does not fit")
        return self._unpack(f"{n}d", 8 * n, 8)


def parse_float64(data: bytes) -> float:
    """std_msgs/Float64: its data."""
    return _Reader(data)._unpack("d", 8, 8)[0]


def parse_clock(data: bytes) -> int:
    """rosgraph_msgs/Clock: its time in ns."""
    return _Reader(data).stamp_ns()


def parse_joint_state(data: bytes) -> tuple[int, list[str], tuple[float, ...]]:
    """sensor_msgs/JointState: (header stamp in ns, name, position); velocity and effort are
    left unread."""
    reader = _Reader(data)
    stamp = reader.stamp_ns()
    reader.string()  # frame_id
    return stamp, reader.strings(), reader.doubles()


def parse_trajectory_point(data: bytes) -> tuple[int, list[str], tuple[tuple[float, ...], ...]]:
    """trajectory_msgs/JointTrajectory: (header stamp in ns, joint_names, (positions, velocities,
    accelerations) of its first point); () when it has no point."""
    reader = _Reader(data)
    stamp = reader.stamp_ns()
    reader.string()  # frame_id
    names = reader.strings()
    if reader.count() == 0:
        return stamp, names, ()
    return stamp, names, (reader.doubles(), reader.doubles(), reader.doubles())


def pack_float64(value: float) -> bytes:
    return FLOAT64.pack(ENCAPSULATION, value)


class _Template:
    """A little-endian message built once; ``slot`` marks where a number goes."""

    def __init__(self) -> None:
        self.buffer = bytearray(ENCAPSULATION)

    def _align(self, size: int) -> None:
        self.buffer += bytes(-(len(self.buffer) - _ORIGIN) % size)

    def count(self, n: int) -> None:
        self._align(4)
        self.buffer += struct.pack("<I", n)

    def string(self, text: str) -> None:
        encoded = text.encode() + b"\x00"
        self.count(len(encoded))
        self.buffer += encoded

    def strings(self, texts: Sequence[str]) -> None:
        self.count(len(texts))
        for text in texts:
            self.string(text)

    def slot(self, layout: struct.Struct, align: int) -> int:
        """Room for ``layout`` at its alignment; its offset."""
        self._align(align)
        offset = len(self.buffer)
        self.buffer += bytes(layout.size)
        return offset

    def doubles(self, n: int) -> tuple[int, struct.Struct]:
        """A float64 sequence of n: its slot's offset and layout."""
        self.count(n)
        layout = struct.Struct(f"<{n}d")
        return (self.slot(layout, 8) if n else len(self.buffer)), layout


def _write_stamp(buffer: bytearray, offset: int, ns: int) -> None:
    _STAMP.pack_into(buffer, offset, *divmod(ns, _NS))


class JointStateWriter:
    """sensor_msgs/JointState of fixed ``names`` and frame_id, one position per name, no
    velocity or effort: ``pack(stamp_ns, positions)`` gives its bytes."""

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        template = _Template()
        self._stamp = template.slot(_STAMP, 4)
        template.string(frame_id)
        template.strings(names)
        self._position, self._positions = template.doubles(len(names))
        template.count(0)  # velocity
        template.count(0)  # effort
        self._buffer = template.buffer

    def pack(self, stamp_ns: int, positions: Sequence[float]) -> bytes:
        _write_stamp(self._buffer, self._stamp, stamp_ns)
        self._positions.pack_into(self._buffer, self._position, *positions)
        return bytes(self._buffer)


class TrajectoryPointWriter:
    """trajectory_msgs/JointTrajectory of fixed ``names`` with one point of positions,
    velocities and accelerations (no effort): ``pack(stamp_ns, p, v, a, time_from_start_ns)``."""

    def __init__(self, names: Sequence[str], frame_id: str = "") -> None:
        template = _Template()
        self._stamp = template.slot(_STAMP, 4)
        template.string(frame_id)
        template.strings(names)
        template.count(1)  # points
        self._fields = [template.doubles(len(names)) for _ in range(3)]
        template.count(0)  # effort
        self._time_from_start = template.slot(_STAMP, 4)
        self._buffer = template.buffer

    def pack(self, stamp_ns: int, positions: Sequence[float], velocities: Sequence[float],
             accelerations: Sequence[float], time_from_start_ns: int) -> bytes:
        buffer = self._buffer
        _write_stamp(buffer, self._stamp, stamp_ns)
        for (offset, layout), values in zip(self._fields, (positions, velocities, accelerations)):
            layout.pack_into(buffer, offset, *values)
        _write_stamp(buffer, self._time_from_start, time_from_start_ns)
        return bytes(buffer)
