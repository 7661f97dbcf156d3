"""In-process hand-over of the per-sample topics between nodes that share a process, as rclcpp's
intra-process communication does.

Nodes create their per-sample publishers and subscriptions with ``create_publisher`` and
``create_subscription`` from here. Outside a composition (no ``enable()``) these are the plain
rclpy ones. In a composition (nodes/loop.py) a publication of a composed topic first calls every
subscription of the process on that topic directly, with the bytes DDS would carry, in the order
published, and then goes to DDS only if a subscriber outside the process listens: the in-process
subscriptions hold no DDS reader, so a topic nobody outside hears costs no DDS publish. The
graph counts the nodes look at (``get_subscription_count``, ``get_publisher_count``) include the
in-process ends.

A publication runs its readers within the call: the plant's tick publishes a sample, the
controller answers inside it, and the plant's command callback runs inside that. Passive readers
(a recorder, the nodes' clocks) publish nothing and are called first, so what they see of
several topics comes in publication order.
"""

from __future__ import annotations

import time
from collections.abc import Callable, Iterable
from typing import Any, Protocol

from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

# [s] how long a publisher trusts its count of outside subscribers: a tool that subscribes
# misses at most this much (matching takes longer anyway); counting costs 3 us a call.
OUTSIDE_COUNT_REFRESH = 0.01

Reader = Callable[[bytes], None]


class Publishing(Protocol):
    """What the nodes use of a publisher: rclpy's Publisher or an InProcessPublisher."""

    def publish(self, msg: Any) -> None: ...

    def get_subscription_count(self) -> int: ...


class Subscribed(Protocol):
    """What the nodes use of a subscription: rclpy's Subscription or an InProcessSubscription."""

    def get_publisher_count(self) -> int: ...


class Hub:
    """The composed topics of one process and their in-process readers, by resolved name."""

    def __init__(self, topics: Iterable[str]) -> None:
        self.topics = frozenset(topics)  # names as the nodes give them (relative or absolute)
        self.readers: dict[str, list[Reader]] = {}
        self._passive: dict[str, int] = {}  # per topic: how many of its first readers are passive

    def composed(self, node: Node, topic: str) -> str | None:
        """The resolved name of ``topic`` if it is handed over in the process, else None."""
        resolved = node.resolve_topic_name(topic)
        wanted = {node.resolve_topic_name(name) for name in self.topics}
        return resolved if resolved in wanted else None

    def add_reader(self, topic: str, reader: Reader, passive: bool = False) -> None:
        readers = self.readers.setdefault(topic, [])
        if passive:
            readers.insert(self._passive.get(topic, 0), reader)
            self._passive[topic] = self._passive.get(topic, 0) + 1
        else:
            readers.append(reader)


class InProcessPublisher:
    """A DDS publisher whose messages first go to the process's readers of its topic."""

    def __init__(self, publisher: Any, readers: list[Reader]) -> None:
        self.publisher = publisher
        self.readers = readers  # the hub's list: readers added later are served too
        self._outside = 0
        self._next_count = 0.0

    def publish(self, msg: Any) -> None:
        data = msg if isinstance(msg, bytes) else serialize_message(msg)
        for reader in self.readers:
            reader(data)
        now = time.monotonic()
        if now >= self._next_count:
            self._outside = self.publisher.get_subscription_count()
            self._next_count = now + OUTSIDE_COUNT_REFRESH
        if self._outside:
            self.publisher.publish(data)

    def get_subscription_count(self) -> int:
        return len(self.readers) + self.publisher.get_subscription_count()

    def __getattr__(self, name: str) -> Any:  # topic_name, qos_profile, ...: the DDS publisher's
        return getattr(self.publisher, name)


class InProcessSubscription:
    """A subscription served by the process's publishers of its topic, without a DDS reader."""

    def __init__(self, node: Node, topic: str) -> None:
        self.node = node
        self.topic_name = topic

    def get_publisher_count(self) -> int:
        # The in-process publishers are DDS publishers too: the graph counts them.
        return self.node.count_publishers(self.topic_name)


_hub: Hub | None = None


def enable(topics: Iterable[str]) -> Hub:
    """Hand ``topics`` over in the process for the publishers and subscriptions made from now."""
    global _hub
    _hub = Hub(topics)
    return _hub


def disable() -> None:
    global _hub
    _hub = None


def create_publisher(node: Node, msg_type: type, topic: str,
                     qos: QoSProfile | int) -> Publishing:
    publisher = node.create_publisher(msg_type, topic, qos)
    resolved = _hub.composed(node, topic) if _hub is not None else None
    if resolved is None:
        return publisher
    assert _hub is not None
    return InProcessPublisher(publisher, _hub.readers.setdefault(resolved, []))


def create_subscription(node: Node, msg_type: type, topic: str, callback: Reader,
                        qos: QoSProfile | int, *, passive: bool = False) -> Subscribed:
    """A raw subscription (``callback`` takes the CDR bytes). ``passive``: the callback only
    reads, it publishes nothing (a recorder); it then sees each message before the others."""
    resolved = _hub.composed(node, topic) if _hub is not None else None
    if resolved is None:
        return node.create_subscription(msg_type, topic, callback, qos, raw=True)
    assert _hub is not None
    _hub.add_reader(resolved, callback, passive)
    return InProcessSubscription(node, resolved)


def add_reader(node: Node, topic: str, reader: Reader, passive: bool = False) -> None:
    """A reader of a composed topic with no subscription object (the nodes' clocks)."""
    assert _hub is not None
    resolved = _hub.composed(node, topic)
    if resolved is None:
        raise ValueError(f"{topic} is not handed over in this process")
    _hub.add_reader(resolved, reader, passive)
