"""The loop's messages in CDR: ``parse_*`` read one with a ``Cursor``; the ``*Writer`` classes
lay one out once, then pack each sample's numbers with its fixed bytes (names, counts, padding)
in one struct call.

A message these parsers cannot read (another encapsulation, say from another DDS vendor) is left
to rclpy's deserializer by the caller; one that neither reads is malformed.
"""

from __future__ import annotations

import struct
from collections.abc import Sequence
from typing import Any

from piezo_control.bags.cdr.fields import Cursor, MessageTemplate
from piezo_control.bags.cdr.wire import ENCAPSULATION, PRIMITIVES, CdrError, time_fields

_FLOAT64 = struct.Struct("<4sd")  # std_msgs/Float64: its data follows the encapsulation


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


def parse_displacement(data: bytes) -> tuple[int, list[str], tuple[float, ...],
                                              tuple[float, ...]]:
    """sensor_msgs/JointState of the plant's displacement: :func:`parse_joint_state`'s
    (stamp in ns, name, position) and its effort (the command [V] the plant held over the
    period before the sample; empty if the driver gives none).

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type.
    """
    cursor = Cursor(data)
    stamp = cursor.time()
    cursor.string_span()  # frame_id
    names, position = cursor.strings(), cursor.sequence(PRIMITIVES["float64"])
    cursor.sequence(PRIMITIVES["float64"])  # velocity
    return stamp, names, position, cursor.sequence(PRIMITIVES["float64"])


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


def parse_command_forecast(data: bytes,
                           efforts: int = 1) -> tuple[int, list[str], list[int], list[float]]:
    """trajectory_msgs/JointTrajectory as a command forecast (eq. (P1)): (header stamp in ns,
    joint_names, each point's time_from_start in ns, each point's first ``efforts`` efforts
    [V], one point's after another's).

    Parameters
    ----------
    data : bytes
        The serialized message, its encapsulation first.
    efforts : int, optional
        The commands a point: one a joint of a forecast of several joints; 1 by default.

    Returns
    -------
    stamp : int
        [ns].
    joint_names : list of str
        The joints.
    offsets : list of int
        Each point's time_from_start [ns].
    commands : list of float
        Each point's first ``efforts`` efforts [V].

    Raises
    ------
    CdrError
        The bytes are no plain-CDR message of this type, or a point has fewer efforts.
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
        if len(effort) < efforts:
            raise CdrError(f"a forecast point without effort{'' if efforts == 1 else ' a joint'}"
                           f" at byte {cursor.pos}")
        commands.extend(effort[:efforts])
        offsets.append(cursor.time())
    return stamp, names, offsets, commands


def pack_float64(value: float) -> bytes:
    """std_msgs/Float64 of ``value`` (a command [V]), little-endian plain CDR."""
    return _FLOAT64.pack(ENCAPSULATION, value)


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
        template = MessageTemplate()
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
        template = MessageTemplate()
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
    """trajectory_msgs/JointTrajectory of fixed ``names`` with ``count`` points, each only an
    effort (the predicted command [V] of each joint) and its time_from_start:
    ``pack(stamp_ns, offsets_ns, commands)`` (eq. (P1)).

    Parameters
    ----------
    names : sequence of str
        The joints (one, or those of a stage of several axes).
    count : int
        The points a message.
    """

    def __init__(self, names: Sequence[str], count: int) -> None:
        self.joints = len(names)
        template = MessageTemplate()
        template.time()
        template.string("")
        template.strings(names)
        template.count(count)  # points
        for _ in range(count):
            for _ in range(3):  # positions, velocities, accelerations
                template.count(0)
            template.sequence(PRIMITIVES["float64"], self.joints)  # effort
            template.time()  # time_from_start
        self._struct, self._fixed = template.packer()

    def pack(self, stamp_ns: int, offsets_ns: Sequence[int], commands: Sequence[float]) -> bytes:
        """One message: the stamp [ns], each point's time after it [ns] and commands [V] (a
        joint's after another's in each point: point j's are commands[n j:n (j + 1)] of n
        joints)."""
        head, *between, tail = self._fixed  # before each effort and each time_from_start
        values: list[Any] = [head, *time_fields(stamp_ns)]
        n = self.joints
        for j, offset in enumerate(offsets_ns):
            values += [between[2 * j], *commands[n * j:n * (j + 1)], between[2 * j + 1],
                       *time_fields(offset)]
        return self._struct.pack(*values, tail)
