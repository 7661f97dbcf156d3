"""CDR, the wire format of ROS 2 messages, without rclpy: its rules, written once, and the loop's
messages packed and parsed by them.

- :mod:`.wire`: the rules of plain CDR (encapsulation, alignment, primitives, Time);
- :mod:`.fields`: a message's fields where the rules put them, read by ``Cursor`` (which
  ``bags.layout`` also walks a message of any type with, to decode whole topics at once) and
  laid out by ``MessageTemplate``;
- :mod:`.messages`: the loop's messages, parsed with a ``Cursor`` and packed by writers built
  on a ``MessageTemplate``.

The nodes take the per-sample topics raw and publish them as bytes, as rclpy's conversion to
Python objects and back was most of their work at 1 kHz (docs/performance.md). No rclpy here:
the codec is tested against it.
"""

from piezo_control.bags.cdr.fields import BYTE_ORDERS, Cursor
from piezo_control.bags.cdr.messages import (
    CommandForecastWriter,
    JointStateWriter,
    TrajectoryPointWriter,
    pack_float64,
    parse_clock,
    parse_command_forecast,
    parse_displacement,
    parse_float64,
    parse_joint_state,
    parse_stamp,
    parse_trajectory_point,
)
from piezo_control.bags.cdr.wire import (
    BIG_ENDIAN,
    COUNT,
    ENCAPSULATION,
    LITTLE_ENDIAN,
    NS_PER_S,
    ORIGIN,
    PRIMITIVES,
    SIZES,
    TIME_FIELDS,
    CdrError,
    padding,
    time_fields,
    time_ns,
)

__all__ = [
    "BIG_ENDIAN", "BYTE_ORDERS", "COUNT", "CdrError", "CommandForecastWriter", "Cursor",
    "ENCAPSULATION", "JointStateWriter", "LITTLE_ENDIAN", "NS_PER_S", "ORIGIN", "PRIMITIVES",
    "SIZES", "TIME_FIELDS", "TrajectoryPointWriter", "pack_float64", "padding", "parse_clock",
    "parse_command_forecast", "parse_displacement", "parse_float64", "parse_joint_state",
    "parse_stamp", "parse_trajectory_point", "time_fields", "time_ns",
]
