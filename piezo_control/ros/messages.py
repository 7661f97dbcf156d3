"""Per-sample messages taken raw and read by the CDR codec; publisher histories by clock mode."""


from __future__ import annotations

from collections.abc import Callable
from typing import TypeVar

from rclpy.node import Node
from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message, serialize_message

from piezo_control.bags import cdr
from piezo_control.params.interface import INPUT_DEPTH, REALTIME_STREAM_DEPTH, STREAM_DEPTH
from piezo_control.ros.realtime import on_deadlines

Parsed = TypeVar("Parsed")


def read_raw(data: bytes, parse: Callable[[bytes], Parsed], msg_type: type) -> Parsed:
    """A message taken raw, read by its piezo_control.bags.cdr parser.

    One in another encapsulation than plain CDR (another DDS vendor's) is re-encoded by rclpy
    first.

    Parameters
    ----------
    data : bytes
        The serialized message.
    parse : callable
        Its cdr parser.
    msg_type : type
        Its message class, for rclpy's re-encoding.

    Returns
    -------
    object
        What ``parse`` reads.

    Raises
    ------
    cdr.CdrError
        Neither reads it: the caller counts it as malformed.
    """
    try:
        return parse(data)
    except cdr.CdrError:
        try:
            plain = serialize_message(deserialize_message(data, msg_type))
        except Exception as error:  # rclpy raises what its C layer reports
            raise cdr.CdrError(f"no {msg_type.__name__}: {error}") from None
        return parse(plain)


def stream_depth(node: Node) -> int:
    """The history of the node's 1 kHz publishers (see STREAM_DEPTH).

    Parameters
    ----------
    node : Node
        The node, its parameters declared.

    Returns
    -------
    int
        REALTIME_STREAM_DEPTH on the wall clock, STREAM_DEPTH in lockstep.
    """
    return REALTIME_STREAM_DEPTH if on_deadlines(node) else STREAM_DEPTH


def stream_history(node: Node) -> QoSProfile:
    """The QoS of the node's 1 kHz publishers: reliable, keep-last :func:`stream_depth` on the
    wall clock; keep-all in lockstep, so a reliable subscriber that keeps all (a recorder on
    sim time) gets every message, however far behind it is: what it has not acknowledged stays
    in the history (docs/safety.md, what lockstep guarantees a recorder).

    Parameters
    ----------
    node : Node
        The node, its parameters declared.

    Returns
    -------
    QoSProfile
        Reliable and volatile, as a plain depth gives.
    """
    if on_deadlines(node):
        return QoSProfile(depth=stream_depth(node))
    return QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=stream_depth(node))


def input_history(node: Node) -> QoSProfile:
    """The QoS of the loop's per-sample inputs (the controller's displacement, the plant's
    voltage_command and forecast): keep-last INPUT_DEPTH, best-effort on the wall clock and
    reliable in lockstep.

    On the wall clock the newest sample is what the loop needs. A reliable reader delivers in
    order: every sample after a lost one waits until the writer learns of the loss and sends it
    again, and across a link that drops for 20 ms that held a stream past the 0.1 s watchdogs
    (docs/hosts.md). A best-effort reader matches the reliable writers and takes what comes; a
    lost command is a stale step, counted. The writers stay reliable, so a reliable recorder
    still gets every sample. In lockstep each step waits for its answer: nothing may be lost.

    Parameters
    ----------
    node : Node
        The node, its parameters declared.

    Returns
    -------
    QoSProfile
        Volatile, keep-last INPUT_DEPTH; best-effort on the wall clock, else reliable.
    """
    reliability = (ReliabilityPolicy.BEST_EFFORT if on_deadlines(node)
                   else ReliabilityPolicy.RELIABLE)
    return QoSProfile(depth=INPUT_DEPTH, reliability=reliability)
