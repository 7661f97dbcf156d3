"""Nodes sharing a process hand samples over in memory (piezo_control.ros.intra_process), and the
`loop` executable that composes plant, controller and reference generator in either clock mode.

The hub's own rules run against stand-in nodes; the rest starts `loop` processes over real DDS.
(That a composed lockstep session's bags equal the three processes' bit for bit is in
test_ros_lockstep.py: its composed session is this in-process composition with its recorder.)
"""

from __future__ import annotations

import random
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest
import yaml
from ros_helpers import ROOT, TopicLog, after_plant_stalls

from piezo_control.bags import cdr
from piezo_control.ros import intra_process

DEMO = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
LOCKSTEP = ["-p", "clock_mode:=lockstep", "-p", "use_sim_time:=true"]


class FakePublisher:
    def __init__(self, topic: str, event_callbacks: object = None) -> None:
        self.topic_name = topic
        self.sent: list[bytes] = []
        self.outside = 0
        self.event_callbacks = event_callbacks

    def publish(self, data: bytes) -> None:
        self.sent.append(data)

    def get_subscription_count(self) -> int:
        return self.outside

    def match(self, count: int) -> None:
        """DDS matched (or unmatched) subscribers outside: ``count`` of them now."""
        self.outside = count
        self.event_callbacks.matched(SimpleNamespace(current_count=count))


class FakeNode:
    """What the hub uses of a node: topic resolution and DDS endpoints (one graph for all)."""

    graph: list[FakePublisher] = []

    def __init__(self) -> None:
        self.publishers: dict[str, FakePublisher] = {}
        self.subscribed: list[str] = []

    def resolve_topic_name(self, topic: str) -> str:
        return topic if topic.startswith("/") else f"/ns/{topic}"

    def create_publisher(self, msg_type: type, topic: str, qos: int,
                         event_callbacks: object = None) -> FakePublisher:
        self.publishers[topic] = FakePublisher(self.resolve_topic_name(topic), event_callbacks)
        self.graph.append(self.publishers[topic])
        return self.publishers[topic]

    def create_subscription(self, msg_type: type, topic: str, callback: object, qos: int,
                            raw: bool) -> str:
        self.subscribed.append(topic)
        return topic

    def count_publishers(self, topic: str) -> int:
        return sum(p.topic_name == topic for p in self.graph)


@pytest.fixture
def hub() -> intra_process.Hub:
    FakeNode.graph.clear()
    return intra_process.Hub(["displacement", "voltage_command"])


def test_in_process_readers_get_the_bytes_in_order_and_dds_only_what_outside_hears(hub):
    plant, controller = FakeNode(), FakeNode()
    seen: list[tuple[str, bytes]] = []
    displacement = hub.create_publisher(plant, object, "displacement", 10)
    command = hub.create_publisher(controller, object, "voltage_command", 10)

    def on_sample(data: bytes, values: object = None) -> None:  # answers within the publication,
        seen.append(("controller", data))  # as the controller does
        command.publish(b"u" + data)

    hub.create_subscription(controller, object, "displacement", on_sample, 10)
    hub.create_subscription(plant, object, "voltage_command",
                            lambda data, values=None: seen.append(("plant", data)), 10)
    recorded = hub.create_subscription(
        FakeNode(), object, "/ns/displacement",
        lambda data, values=None: seen.append(("recorder", data)), 10, passive=True)
    other = hub.create_subscription(plant, object, "reference", print, 10)
    assert plant.subscribed == ["reference"] and controller.subscribed == []  # no DDS readers
    assert other == "reference"  # not composed: rclpy's own subscription
    displacement.publish(b"x0")
    displacement.publish(b"x1")
    # The passive reader first; the command's callback runs inside the sample's publication.
    assert seen == [("recorder", b"x0"), ("controller", b"x0"), ("plant", b"ux0"),
                    ("recorder", b"x1"), ("controller", b"x1"), ("plant", b"ux1")]
    assert plant.publishers["displacement"].sent == []  # nobody outside: no DDS publication
    assert displacement.get_subscription_count() == 2  # controller and recorder
    assert recorded.get_publisher_count() == 1
    plant.publishers["displacement"].match(1)  # a subscriber outside: at once on DDS
    displacement.publish(b"x2")
    assert plant.publishers["displacement"].sent == [b"x2"]
    assert displacement.get_subscription_count() == 3
    plant.publishers["displacement"].match(0)  # and gone
    displacement.publish(b"x3")
    assert plant.publishers["displacement"].sent == [b"x2"]


def test_readers_get_the_values_packed_and_bytes_only_where_needed(hub):
    """publish_values: the values to every reader, the bytes packed only for a reader that
    needs them (a passive one: the recorder) or a subscriber outside, once per publication."""
    plant, controller = FakeNode(), FakeNode()
    displacement = hub.create_publisher(plant, object, "displacement", 10)
    seen: list[tuple[str, object, object]] = []
    packed: list[int] = []

    def pack(k: int) -> bytes:
        packed.append(k)
        return b"x%d" % k

    hub.create_subscription(
        controller, object, "displacement",
        lambda data, values=None: seen.append(("controller", data, values)), 10)
    displacement.publish_values((0, ["stage"], (1.5,)), lambda: pack(0))
    assert seen == [("controller", None, (0, ["stage"], (1.5,)))] and packed == []
    hub.create_subscription(
        FakeNode(), object, "/ns/displacement",
        lambda data, values=None: seen.append(("recorder", data, values)), 10, passive=True)
    displacement.publish_values((1, ["stage"], (2.5,)), lambda: pack(1))
    assert seen[1:] == [("recorder", b"x1", (1, ["stage"], (2.5,))),
                        ("controller", b"x1", (1, ["stage"], (2.5,)))]
    assert packed == [1] and plant.publishers["displacement"].sent == []
    plant.publishers["displacement"].match(1)
    displacement.publish_values((2, ["stage"], (3.5,)), lambda: pack(2))
    assert packed == [1, 2] and plant.publishers["displacement"].sent == [b"x2"]


class FakeClock:
    def __init__(self) -> None:
        self.set_to: list[int] = []

    def set_ros_time_override(self, time: object) -> None:
        self.set_to.append(time.nanoseconds)


class SimTimeNode(FakeNode):
    """A node on sim time: its /clock subscription (its time source's) and its clock."""

    def __init__(self) -> None:
        super().__init__()
        self.subscriptions = [SimpleNamespace(topic_name="/clock")]
        self.clock = FakeClock()
        self.due = False  # its timer is due, the executor has yet to run it
        self.timers = [SimpleNamespace(clock=self.clock, is_ready=lambda: self.due)]

    def get_parameter(self, name: str) -> SimpleNamespace:
        return SimpleNamespace(value=True)

    def destroy_subscription(self, subscription: object) -> None:
        self.subscriptions.remove(subscription)

    def get_clock(self) -> FakeClock:
        return self.clock


def test_the_composed_clocks_are_set_before_a_turn_not_at_each_clock():
    """Each setting of a node's clock queues an event in the executor, and a call of each timer
    due: set at each /clock (one every ten lockstep samples), three clocks queued more than the
    episode's turns served, and every other event waited behind them. SimClock takes each
    /clock at once (``seconds``) and sets the clocks when the executor turns (``push``), once
    per change, and not while a timer due has yet to run."""
    from piezo_control.ros.nodes.loop import SimClock

    FakeNode.graph.clear()
    hub = intra_process.Hub(["/clock"])
    nodes = [SimTimeNode() for _ in range(3)]
    sim_clock = SimClock(nodes, hub)
    assert all(node.subscriptions == [] for node in nodes)  # /clock comes through the hub
    clock = hub.create_publisher(nodes[0], object, "/clock", 10)
    for ns in (10_000_000, 20_000_000):
        clock.publish_values(ns, bytes)
    assert sim_clock.seconds() == 0.02
    assert all(node.clock.set_to == [] for node in nodes)
    sim_clock.push()
    sim_clock.push()  # nothing new
    clock.publish_values(30_000_000, bytes)
    nodes[1].due = True
    sim_clock.push()  # held: a timer due at 20 ms has not run
    assert all(node.clock.set_to == [20_000_000] for node in nodes)
    nodes[1].due = False
    clock.publish_values(0, bytes)  # a new episode: back to 0
    sim_clock.push()
    assert all(node.clock.set_to == [20_000_000, 0] for node in nodes)


def test_without_a_composition_nodes_get_rclpy_endpoints():
    node, hub = FakeNode(), intra_process.Hub()
    publisher = hub.create_publisher(node, object, "displacement", 10)
    publisher.publish(b"x0")
    publisher.publish_values((1, ["stage"], (2.5,)), lambda: b"x1")
    # every message goes to the rclpy publisher, values or not
    assert node.publishers["displacement"].sent == [b"x0", b"x1"]
    assert publisher.publisher is node.publishers["displacement"]
    assert hub.create_subscription(node, object, "displacement", print, 10) == "displacement"


def start_loop(ros_args: list[str], log: Path):
    from piezo_control.ros.processes import start_node

    return start_node("loop", ros_args, log=log)


def logs(path: Path) -> str:
    return "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(path.glob("*.log")))


@pytest.mark.slow
def test_loop_in_real_time_closes_the_loop_for_outside_subscribers(ros_env, ros_client,
                                                                   tmp_path):
    from piezo_control.ros.processes import stop

    state = TopicLog(ros_client, "/controller_state")
    displacement = TopicLog(ros_client, "/displacement")
    process = start_loop(DEMO, tmp_path / "loop.log")
    try:
        assert ros_client.spin_until(lambda: len(state.rows) > 200, 60.0), logs(tmp_path)
        displacement.take()
        ros_client.spin_for(3.0)
        stamps, _ = displacement.take()
        print(f"\ndisplacement received outside: {stamps.size / 3.0:.0f} per s")
        # as test_ros_loop: the stamps on the 1 ms grid, strictly increasing, each once (how
        # many come in a wall second is the loaded machine's: `piezo bench loop`)
        steps = np.diff(stamps) / 1e-3
        assert stamps.size > 1 and np.allclose(steps, np.round(steps), rtol=0.0, atol=1e-6)
        assert steps.min() > 0.5
        state_stamps, values = state.take()
        assert state_stamps.size > 1 and np.all(np.diff(state_stamps) > 0.5e-3)
        # The demo's controller tracks: after a second of start (its ramp) and away from the
        # plant's stalls (the machine's), within 1 um RMS (0.028 um as the demo's table
        # says; 0 V gives 35 um, PI 3.6 um).
        keep = (state_stamps >= state_stamps[0] + 1.0) & ~after_plant_stalls(state_stamps)
        assert keep.sum() > 100, "the plant skipped ticks throughout: the machine had no CPU"
        rms = float(np.sqrt(np.mean(values["error"][keep] ** 2)))
        print(f"tracking outside: {rms * 1e9:.0f} nm RMS")
        assert rms < 1e-6
        # Parameters of the composed nodes, set and read while the loop runs.
        ros_client.set_or_raise("/controller", {"kp": 12000.0})
        assert ros_client.get_parameters("/controller", ["kp"]) == {"kp": 12000.0}
        assert ros_client.get_parameters("/loop", ["record"]) == {"record": ""}
        ros_client.set_or_raise("/reference_generator", {"amplitude": 40e-6})
        assert ros_client.get_parameters("/plant", ["clock_mode"]) == {"clock_mode": "realtime"}
    finally:
        code = stop(process)
        for log in (state, displacement):
            ros_client.node.destroy_subscription(log.subscription)
    assert code == 0, logs(tmp_path)


def bag_topics(bag: Path) -> dict[str, dict[str, object]]:
    """metadata.yaml's topics: name -> type, QoS, type hash and message count."""
    info = yaml.safe_load((bag / "metadata.yaml").read_text())["rosbag2_bagfile_information"]
    return {entry["topic_metadata"]["name"]: {**entry["topic_metadata"],
                                              "count": entry["message_count"]}
            for entry in info["topics_with_message_count"]}


@pytest.mark.slow
def test_loop_records_in_process_the_bag_a_recorder_process_writes(ros_env, tmp_path):
    """A lockstep `loop` with record:=DIR and, beside it, a recorder in its own process (an
    outside subscriber of every topic): the same messages, types, QoS and type hashes."""
    import subprocess

    from test_ros_lockstep import contents

    from piezo_control.ros.processes import node_command, start_node, stop

    inside, outside = tmp_path / "inside", tmp_path / "outside"
    # A domain of their own: the outside recorder records whatever it discovers on a topic, and
    # no endpoint of the session's other nodes may join its bag.
    env = {**ros_env, "ROS_DOMAIN_ID": str(random.randint(201, 232))}
    recorder = start_node("recorder", ["-p", f"output:={outside}"], env,
                          log=tmp_path / "rec.log")
    try:
        result = subprocess.run(
            node_command("loop", [*DEMO, *LOCKSTEP, "-p", "lockstep_duration:=0.5",
                                  "-p", "lockstep_subscribers:=3", "-p", f"record:={inside}"]),
            env=env, capture_output=True, text=True, timeout=180, stdin=subprocess.DEVNULL)
    finally:
        stop(recorder)
    assert result.returncode == 0, result.stdout + result.stderr
    assert "lockstep: 500 samples, 0 timeouts" in result.stdout
    ours, theirs = bag_topics(inside), bag_topics(outside)
    assert set(ours) == {"/displacement", "/reference", "/voltage_command", "/controller_state"}
    differing = {topic: {key: (value, theirs.get(topic, {}).get(key))
                         for key, value in ours[topic].items()
                         if value != theirs.get(topic, {}).get(key)}
                 for topic in ours if ours[topic] != theirs.get(topic)}
    assert not differing and set(theirs) == set(ours), f"in / outside the process: {differing}"
    for topic in ("/displacement", "/voltage_command", "/controller_state"):
        assert ours[topic]["count"] == 500
    a, b = contents(inside), contents(outside)
    assert a == b
    stamps = [cdr.parse_joint_state(data)[0] for data in a["/displacement"]]
    assert stamps == [k * 1_000_000 for k in range(500)]


@pytest.mark.slow
def test_lockstep_loop_serves_parameters_mid_episode(ros_env, ros_client, tmp_path):
    """An endless lockstep episode hands every answer over at once; the executor still serves
    parameter sets and gets, and SIGINT ends the process cleanly."""
    from piezo_control.ros.processes import stop

    state = TopicLog(ros_client, "/controller_state")
    process = start_loop([*DEMO, *LOCKSTEP], tmp_path / "loop.log")
    try:
        assert ros_client.spin_until(lambda: len(state.rows) > 1000, 60.0), logs(tmp_path)
        for kp in (11000.0, 13000.0):
            ros_client.set_or_raise("/controller", {"kp": kp})
            assert ros_client.get_parameters("/controller", ["kp"]) == {"kp": kp}
        before = state.rows[-1][0]  # sim time runs on after them
        assert ros_client.spin_until(lambda: state.rows[-1][0] > before + 0.5, 30.0)
    finally:
        code = stop(process)
        ros_client.node.destroy_subscription(state.subscription)
    assert code == 0, logs(tmp_path)
    # The generator's reference is taken once at start, not rebuilt as each parameter is declared.
    assert logs(tmp_path).count("learning memory cleared") == 1, logs(tmp_path)
