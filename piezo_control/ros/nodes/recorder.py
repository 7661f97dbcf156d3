"""recorder: writes topics to a rosbag2 bag (MCAP storage), as ``ros2 bag record`` would.

Subscribes each topic of ``topics`` (relative names resolve in the node's namespace) once a
publisher of it appears, so topics that start later are recorded from then on. Messages are
taken serialized (raw), never deserialized, and written with the reception time as log (and
publish) time. The subscription QoS follows the
publishers as rosbag2 does: reliable / transient local only if every publisher offers it.
On sim time (``use_sim_time: true``, a lockstep run) each subscription keeps all instead of
``qos_depth``, as the lockstep publishers do: a slow recorder holds the samples back rather than
lose them (docs/safety.md); its timers stay on the wall clock.
On SIGINT or SIGTERM the bag is closed and the count per topic printed as ``TOPIC: COUNT``; on
sim time what the subscriptions still hold is written first (DRAIN_LIMIT at most).
Setting ``output`` while recording closes the bag the same way and goes on in the new one
(``ros2 param set /recorder output NEW_DIR``): one recorder serves a series of runs.
``~/message_counts`` (std_srvs/Trigger) answers the current bag's counts as ``TOPIC: COUNT``
lines, so a caller can wait for the last messages of a run before it closes the bag.
See piezo_control.bags.writer for what a SIGKILL leaves. In the ``loop`` composition
(``-p record:=DIR``) the recorder takes the loop's topics from the process's publishers directly.
"""

from __future__ import annotations

import importlib
import time
from collections.abc import Sequence
from functools import partial
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.qos import (
    DurabilityPolicy,
    HistoryPolicy,
    QoSProfile,
    ReliabilityPolicy,
)
from rclpy.topic_endpoint_info import TopicEndpointInfo
from std_srvs.srv import Trigger

from piezo_control.dependencies import BAGS, require

# Before the bag writer imports mcap: a missing one is one line and exit 2, not a traceback.
require(*BAGS, for_="the recorder")

from piezo_control.bags.config import RecorderConfig  # noqa: E402
from piezo_control.bags.writer import BagWriter, format_qos  # noqa: E402
from piezo_control.ros.executor import PiezoNode, StopFlag  # noqa: E402
from piezo_control.ros.executor import main as run_nodes  # noqa: E402
from piezo_control.ros.intra_process import Hub  # noqa: E402
from piezo_control.ros.parameter_requests import ServingExecutor  # noqa: E402
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters  # noqa: E402

DISCOVERY_PERIOD = 0.5  # [s] how often the graph is checked for topics not yet recorded
POLL_PERIOD = 0.1  # [s] how often an idle chunk is checked for its age (see BagWriter.poll)
# At a stop on sim time the subscriptions' backlog is written until none came for DRAIN_QUIET,
# DRAIN_LIMIT at most (piezo_control.ros.processes.stop waits 10 s before SIGKILL).
DRAIN_QUIET = 0.2  # [s]
DRAIN_LIMIT = 5.0  # [s]


def message_class(msgtype: str) -> type:
    """The Python class of a message type (needed for its type support, even when raw).

    Parameters
    ----------
    msgtype : str
        'pkg/msg/Name'.

    Returns
    -------
    type
        The class.

    Raises
    ------
    ImportError, AttributeError, ValueError
        No such type is installed, or the name is not of that form.
    """
    package, namespace, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.{namespace}"), name)


def _duration(nanoseconds: int) -> dict[str, int]:
    return {"sec": nanoseconds // 1_000_000_000, "nsec": nanoseconds % 1_000_000_000}


def qos_dict(qos: QoSProfile) -> dict[str, Any]:
    """A QoS profile in the form of rosbag2's metadata version 9.

    Parameters
    ----------
    qos : QoSProfile
        A publisher's profile.

    Returns
    -------
    dict of str to object
        Its policies by rosbag2's names.
    """
    return {
        "history": qos.history.name.lower(),
        "depth": qos.depth,
        "reliability": qos.reliability.name.lower(),
        "durability": qos.durability.name.lower(),
        "deadline": _duration(qos.deadline.nanoseconds),
        "lifespan": _duration(qos.lifespan.nanoseconds),
        "liveliness": qos.liveliness.name.lower(),
        "liveliness_lease_duration": _duration(qos.liveliness_lease_duration.nanoseconds),
        "avoid_ros_namespace_conventions": qos.avoid_ros_namespace_conventions,
    }


def subscription_qos(publishers: Sequence[TopicEndpointInfo], depth: int,
                     keep_all: bool = False) -> QoSProfile:
    """The recorder's QoS for a topic: reliable and transient local only if all publishers
    are, so every publisher matches.

    Parameters
    ----------
    publishers : sequence of TopicEndpointInfo
        The topic's publishers.
    depth : int
        The history depth.
    keep_all : bool, optional
        Keep all (lockstep: a reliable publisher that keeps all then holds back what the
        recorder has not taken), not the last ``depth``. Discovery does not carry a publisher's
        history, so the caller says.

    Returns
    -------
    QoSProfile
        Keep-last of ``depth``, or keep-all.
    """
    offered = [info.qos_profile for info in publishers]
    reliable = all(q.reliability == ReliabilityPolicy.RELIABLE for q in offered)
    latched = all(q.durability == DurabilityPolicy.TRANSIENT_LOCAL for q in offered)
    return QoSProfile(
        history=HistoryPolicy.KEEP_ALL if keep_all else HistoryPolicy.KEEP_LAST, depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE)


class RecorderNode(PiezoNode):
    """Records its ``topics`` to a rosbag2 bag (the module's docstring).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub (nodes/loop.py): its topics are recorded from the process's
        publishers; None: every topic over DDS.
    **node_options
        rclpy Node's other arguments (``parameter_overrides``).
    """

    def __init__(self, hub: Hub | None = None, **node_options: Any) -> None:
        super().__init__("recorder", hub, **node_options)
        self.config = declare_parameters(self, RecorderConfig)
        accept_parameter_sets(self, RecorderConfig, self._apply)
        self.wanted = [self.resolve_topic_name(name) for name in self.config.topics]
        self.depth = self.config.qos_depth
        self.sim_time = bool(self.get_parameter("use_sim_time").value)  # lockstep: keep all
        self.last_message = time.monotonic()
        # topic -> BagWriter.add_topic's arguments, for the next bag when output changes
        self.recorded: dict[str, tuple[str, str, str]] = {}
        self.writer = self._open(self.config.output)  # run_nodes: message, exit 2
        self.cpu_start = time.process_time()
        # On the wall clock also on sim time: /clock starts only once the recorder subscribed.
        wall = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(DISCOVERY_PERIOD, self._discover, clock=wall)
        self.create_timer(POLL_PERIOD, lambda: self.writer.poll(), clock=wall)
        self.create_service(Trigger, "~/message_counts", self._on_message_counts)
        self.get_logger().info(f"recording {', '.join(self.wanted)} to {self.writer.path}")
        self._discover()

    def _open(self, output: str) -> BagWriter:
        """A new bag with the topics recorded so far; ValueError if ``output`` exists."""
        try:
            writer = BagWriter(output or time.strftime("recording_%Y_%m_%d-%H_%M_%S"))
        except FileExistsError as error:
            raise ValueError(str(error)) from error
        for topic, info in self.recorded.items():
            writer.add_topic(topic, *info)
        return writer

    def _apply(self, changes: dict[str, Any]) -> None:
        config = self.config.with_changes(changes)  # ValueError: refused, nothing changed
        if "output" in changes:
            writer = self._open(config.output)
            self._close(self.writer)
            self.writer = writer
            self.get_logger().info(f"recording to {writer.path}")
        self.config = config

    def _on_message_counts(self, request: Trigger.Request,
                           response: Trigger.Response) -> Trigger.Response:
        response.success = True
        response.message = "\n".join(f"{t}: {n}" for t, n in self.writer.counts.items())
        return response

    def _discover(self) -> None:
        types = dict(self.get_topic_names_and_types())
        for topic in self.wanted:
            if topic in self.recorded or topic not in types:
                continue
            publishers = self.get_publishers_info_by_topic(topic)
            if not publishers:
                continue  # only subscribers so far: wait for a publisher to follow its QoS
            msgtype = types[topic][0]
            if len(types[topic]) > 1:
                self.get_logger().warning(f"{topic} has several types {types[topic]}; "
                                          f"recording {msgtype}")
            try:
                cls = message_class(msgtype)
            except (ImportError, AttributeError, ValueError):
                self.get_logger().error(f"{topic}: type {msgtype} not installed, not recorded")
                self.wanted.remove(topic)
                continue
            self.recorded[topic] = (msgtype,
                                    format_qos([qos_dict(p.qos_profile) for p in publishers]),
                                    str(publishers[0].topic_type_hash))
            self.writer.add_topic(topic, *self.recorded[topic])
            self.hub.create_subscription(
                self, cls, topic, partial(self._on_message, topic),
                subscription_qos(publishers, self.depth, keep_all=self.sim_time), passive=True)
            self.get_logger().info(f"recording {topic} ({msgtype})")

    def _on_message(self, topic: str, data: bytes, values: object = None) -> None:
        # Reception time on the system clock, as rosbag2's log time. The middleware's own
        # timestamps (message info) would be better, but the EventsExecutor of this rclpy
        # build fails on callbacks that take the message info.
        self.writer.write(topic, data, time.time_ns())
        self.last_message = time.monotonic()

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Record until ``stop``, then close the bag (on sim time, once the backlog is in)."""
        try:
            super().run(executor, stop)
            if self.sim_time:
                self._drain(executor)
        finally:
            self.close()

    def _drain(self, executor: ServingExecutor) -> None:
        """Write what the subscriptions hold: a lockstep episode outruns a recorder short of
        CPU, and whoever stops it after the episode must not cut off its backlog."""
        self.last_message = time.monotonic()
        end = self.last_message + DRAIN_LIMIT
        while (now := time.monotonic()) < end and now - self.last_message < DRAIN_QUIET:
            executor.spin_once(timeout_sec=DRAIN_QUIET)

    def close(self) -> None:
        """Close the current bag (also when the node runs in a composition: nodes/loop.py)."""
        self._close(self.writer)

    def _close(self, writer: BagWriter) -> None:
        """Close ``writer``'s bag and print its counts and the CPU spent on it per message."""
        counts = writer.close()
        total = sum(counts.values())
        cpu, self.cpu_start = time.process_time() - self.cpu_start, time.process_time()
        print(f"bag {writer.path}: {total} messages", flush=True)
        for topic, count in counts.items():
            print(f"{topic}: {count}", flush=True)
        if total:
            print(f"cpu per message: {cpu / total * 1e6:.1f} us", flush=True)


def main(args: list[str] | None = None) -> int:
    """Run the recorder until SIGINT or SIGTERM, then close its bag.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((RecorderNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
