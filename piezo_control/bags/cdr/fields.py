"""A message's fields where the rules of :mod:`.wire` put them: ``Cursor`` reads them in
place, from one field to the next; ``MessageTemplate`` lays a little-endian message out field by
field, its numbers left to be packed into it later.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence

from piezo_control.bags.cdr.wire import (
    BIG_ENDIAN,
    COUNT,
    ENCAPSULATION,
    LITTLE_ENDIAN,
    ORIGIN,
    SIZES,
    TIME_FIELDS,
    CdrError,
    padding,
    time_ns,
)

# The struct prefix of each byte order; here, not in .wire, as CPython 3.11 compiles a method
# call on an imported name (BYTE_ORDERS.get) as an attribute load: a Cursor 20% slower.
BYTE_ORDERS = {LITTLE_ENDIAN: "<", BIG_ENDIAN: ">"}
_TIME_FORMAT = "".join(fmt for _, fmt in TIME_FIELDS)
_TIME = struct.Struct("<" + _TIME_FORMAT)  # as the writers here send it
_TIME_ALIGN = SIZES[TIME_FIELDS[0][1]]
# a count and a Time, read in each byte order
_ORDERED = {order: (struct.Struct(order + COUNT), struct.Struct(order + _TIME_FORMAT))
            for order in BYTE_ORDERS.values()}


class Cursor:
    """A read position in one message, moved by the rules of plain CDR; CdrError where the
    bytes break them.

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


class MessageTemplate:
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
