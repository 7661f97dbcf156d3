"""In-process hand-over of the per-sample topics between nodes that share a process, as rclcpp's
intra-process communication does.

Nodes create their per-sample publishers and subscriptions with the ``create_publisher`` and
``create_subscription`` of their :class:`Hub`. A node outside a composition has a hub of no
topics: every message goes to DDS. In a composition (nodes/loop.py) every node is given the
composition's hub, and a publication of a composed topic first calls every subscription of the
hub on that topic directly, in the order published, and then goes to DDS only if a subscriber
outside the process listens: the in-process subscriptions hold no DDS reader, so a topic nobody
outside hears costs no DDS publish. A node publishing with
``publish_values(values, pack, *args)`` hands the readers the values ``pack(*args)`` packs
(those the topic's parser reads from the bytes, to the bit), so no reader of the process parses
what a node of the process packed, and the bytes are packed only for the readers needing them (a
recorder) and for DDS. The graph counts the nodes look at (``get_subscription_count``,
``get_publisher_count``) include the in-process ends.

A publication runs its readers within the call: the plant's tick publishes a sample, the
controller answers inside it, and the plant's command callback runs inside that. Passive readers
(a recorder, the nodes' clocks) publish nothing and are called first, so what they see of
several topics comes in publication order.
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any, Protocol

from rclpy.event_handler import PublisherEventCallbacks, QoSPublisherMatchedInfo
from rclpy.node import Node
from rclpy.qos import QoSProfile
from rclpy.serialization import serialize_message

# A reader gets the CDR bytes (None when no reader of the topic needs them and no subscriber
# outside hears it) and, from a publisher of the process, the values its parser would read from
# them (None: parse the bytes).
Reader = Callable[[bytes | None, Any], None]


class Publishing(Protocol):
    """What the nodes use of a publisher: a DdsPublisher or an InProcessPublisher."""

    def publish(self, msg: Any) -> None: ...

    def publish_values(self, values: Any, pack: Callable[..., bytes], *args: Any) -> None: ...

    def get_subscription_count(self) -> int: ...


class Subscribed(Protocol):
    """What the nodes use of a subscription: rclpy's Subscription or an InProcessSubscription."""

    def get_publisher_count(self) -> int: ...


class DdsPublisher:
    """A node's publisher of a topic not handed over in memory: every message goes to DDS.

    Parameters
    ----------
    publisher : Publisher
        rclpy's publisher; its other attributes are this one's.
    """

    def __init__(self, publisher: Any) -> None:
        self.publisher = publisher

    def publish(self, msg: Any) -> None:
        """Publish a message, or its CDR bytes."""
        self.publisher.publish(msg)

    def publish_values(self, values: Any, pack: Callable[..., bytes], *args: Any) -> None:
        """Publish ``pack(*args)``'s bytes (``values``, their parsed form, has no reader here).

        Parameters
        ----------
        values : object
            The values the topic's parser reads from the bytes.
        pack : callable
            ``pack(*args)``: the message's CDR bytes.
        *args
            ``pack``'s arguments.
        """
        self.publisher.publish(pack(*args))

    def __getattr__(self, name: str) -> Any:  # get_subscription_count, topic_name, ...
        return getattr(self.publisher, name)


class InProcessPublisher:
    """A DDS publisher whose messages first go to the process's readers of its topic.

    It counts the subscribers outside the process from the publisher's matched events, so one
    is served from the sample DDS matches it (a lockstep run passes hundreds of samples in the
    time a polled count would be trusted).

    Parameters
    ----------
    node : Node
        The publishing node.
    msg_type : type
        The message class.
    topic : str
        The topic as the node names it.
    qos : QoSProfile or int
        Its QoS, or a depth.
    readers : list of Reader
        The hub's readers of the topic, in the order they are called (added later: served too).
    byte_readers : list of Reader
        Those of them that need the bytes.
    """

    def __init__(self, node: Node, msg_type: type, topic: str, qos: QoSProfile | int,
                 readers: list[Reader], byte_readers: list[Reader]) -> None:
        self.publisher = node.create_publisher(
            msg_type, topic, qos, event_callbacks=PublisherEventCallbacks(matched=self._matched))
        self.readers = readers  # the hub's lists: readers added later are served too
        self.byte_readers = byte_readers
        self._outside = self.publisher.get_subscription_count()

    def _matched(self, info: QoSPublisherMatchedInfo) -> None:
        self._outside = info.current_count

    def publish(self, msg: Any) -> None:
        """A message, or its CDR bytes, to every reader of the hub, and to DDS if a subscriber
        outside listens."""
        data = msg if isinstance(msg, bytes) else serialize_message(msg)
        for reader in self.readers:
            reader(data, None)
        if self._outside > 0:
            self.publisher.publish(data)

    def publish_values(self, values: Any, pack: Callable[..., bytes], *args: Any) -> None:
        """``values`` to every reader of the hub, and ``pack(*args)``'s bytes, made only if a
        reader of the process or a subscriber outside needs them.

        Parameters
        ----------
        values : object
            The values the topic's parser reads from the bytes, to the bit.
        pack : callable
            ``pack(*args)``: the message's CDR bytes.
        *args
            ``pack``'s arguments.
        """
        outside = self._outside > 0
        data = pack(*args) if outside or self.byte_readers else None
        for reader in self.readers:
            reader(data, values)
        if outside:
            self.publisher.publish(data)

    def get_subscription_count(self) -> int:
        """The subscriptions of the topic, in the process and outside."""
        return len(self.readers) + self.publisher.get_subscription_count()

    def __getattr__(self, name: str) -> Any:  # topic_name, qos_profile, ...: the DDS publisher's
        return getattr(self.publisher, name)


class InProcessSubscription:
    """A subscription served by the hub's publishers of its topic, without a DDS reader.

    Parameters
    ----------
    node : Node
        The subscribing node.
    topic : str
        The topic's resolved name.
    """

    def __init__(self, node: Node, topic: str) -> None:
        self.node = node
        self.topic_name = topic

    def get_publisher_count(self) -> int:
        """The publishers of the topic: the in-process ones are DDS publishers too, so the
        graph counts them."""
        return self.node.count_publishers(self.topic_name)


class Hub:
    """The composed topics of one composition and their in-process readers, by resolved name.

    Parameters
    ----------
    topics : iterable of str, optional
        The topics handed over in memory, as the nodes name them (relative or absolute); none
        by default: every endpoint is DDS's.
    """

    def __init__(self, topics: Iterable[str] = ()) -> None:
        self.topics = frozenset(topics)
        self.readers: dict[str, list[Reader]] = {}
        self.byte_readers: dict[str, list[Reader]] = {}  # per topic: the readers needing bytes
        self._passive: dict[str, int] = {}  # per topic: how many of its first readers are passive

    def composed(self, node: Node, topic: str) -> str | None:
        """The resolved name of ``topic`` if it is handed over in memory.

        Parameters
        ----------
        node : Node
            The node whose namespace resolves the names.
        topic : str
            The topic as the node names it.

        Returns
        -------
        str or None
            Its resolved name, None if the hub does not hand it over.
        """
        resolved = node.resolve_topic_name(topic)
        wanted = {node.resolve_topic_name(name) for name in self.topics}
        return resolved if resolved in wanted else None

    def create_publisher(self, node: Node, msg_type: type, topic: str,
                         qos: QoSProfile | int) -> Publishing:
        """A per-sample publisher of ``node``.

        Parameters
        ----------
        node : Node
            The publishing node.
        msg_type : type
            The message class.
        topic : str
            The topic as the node names it.
        qos : QoSProfile or int
            Its QoS, or a depth.

        Returns
        -------
        Publishing
            An InProcessPublisher on a composed topic, else a DdsPublisher.
        """
        resolved = self.composed(node, topic)
        if resolved is None:
            return DdsPublisher(node.create_publisher(msg_type, topic, qos))
        return InProcessPublisher(node, msg_type, topic, qos, self.readers.setdefault(resolved, []),
                                  self.byte_readers.setdefault(resolved, []))

    def create_subscription(self, node: Node, msg_type: type, topic: str, callback: Reader,
                            qos: QoSProfile | int, *, passive: bool = False) -> Subscribed:
        """A raw per-sample subscription of ``node``.

        Parameters
        ----------
        node : Node
            The subscribing node.
        msg_type : type
            The message class.
        topic : str
            The topic as the node names it.
        callback : Reader
            ``callback(data, values)``; from DDS ``callback(data)``, so ``values`` must default
            to None.
        qos : QoSProfile or int
            Its QoS, or a depth.
        passive : bool, optional
            The callback only reads, it publishes nothing (a recorder): it then sees each
            message before the others, and always its bytes.

        Returns
        -------
        Subscribed
            An InProcessSubscription on a composed topic, else rclpy's raw Subscription.
        """
        resolved = self.composed(node, topic)
        if resolved is None:
            return node.create_subscription(msg_type, topic, callback, qos, raw=True)
        self._add_reader(resolved, callback, passive, needs_bytes=passive)
        return InProcessSubscription(node, resolved)

    def add_reader(self, node: Node, topic: str, reader: Reader) -> None:
        """A passive reader of a composed topic's values with no subscription object (the
        nodes' clocks): called before the other readers, given the values only.

        Parameters
        ----------
        node : Node
            The node whose namespace resolves ``topic``.
        topic : str
            A composed topic.
        reader : Reader
            ``reader(data, values)``; ``data`` may be None.

        Raises
        ------
        ValueError
            The hub does not hand ``topic`` over.
        """
        resolved = self.composed(node, topic)
        if resolved is None:
            raise ValueError(f"{topic} is not handed over in this process")
        self._add_reader(resolved, reader, passive=True)

    def _add_reader(self, topic: str, reader: Reader, passive: bool = False,
                    needs_bytes: bool = False) -> None:
        readers = self.readers.setdefault(topic, [])
        if passive:
            readers.insert(self._passive.get(topic, 0), reader)
            self._passive[topic] = self._passive.get(topic, 0) + 1
        else:
            readers.append(reader)
        if needs_bytes:
            self.byte_readers.setdefault(topic, []).append(reader)
