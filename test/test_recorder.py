"""The recorder against a 1 kHz publisher of known messages on the four package topics.

Where nothing may be lost the recorder runs as in lockstep (use_sim_time: its subscriptions keep
all) beside a publisher that keeps all: reliable delivery then holds messages back rather than
drop them, however loaded the machine, so the counts are exact. What a wall-clock recorder
(keeping the last STREAM_DEPTH) loses on a loaded machine is measured by `piezo bench loop`
(its recorder column), not asserted.

Every process runs on a random ROS_DOMAIN_ID limited to localhost, so parallel test runs and
other machines do not cross-talk. Run as a script (``publish``), this module is that publisher.
"""

from __future__ import annotations

import os
import random
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml
from mcap.reader import make_reader
from rosbags.rosbag2 import Reader
from rosbags.typesys import Stores, get_types_from_msg, get_typestore

from piezo_control.bags.reader import load_run
from piezo_control.bags.repair import is_complete
from piezo_control.bags.writer import METADATA_FILE
from piezo_control.params.interface import STREAM_DEPTH
from piezo_control.ros.processes import stop

ROOT = Path(__file__).resolve().parent.parent
RATE = 1000.0  # [Hz] per topic
TYPES = {"/displacement": "sensor_msgs/msg/JointState",
         "/reference": "trajectory_msgs/msg/JointTrajectory",
         "/voltage_command": "std_msgs/msg/Float64",
         "/controller_state": "sensor_msgs/msg/JointState"}
STATE_NAMES = ["reference", "displacement", "error", "command"]
COUNT_LINE = re.compile(r"^(/\S+): (\d+)$", re.MULTILINE)


def publish(count: int) -> None:
    """Publish message k = 0, 1, ..., count - 1 at t0 + k / RATE (or as soon after as this
    process gets to it) on the four topics; value k everywhere, header stamp = the wall time of
    publication. Waits for a subscriber on each topic first; keeps all it has not delivered."""
    import rclpy
    from rclpy.qos import HistoryPolicy, QoSProfile, ReliabilityPolicy
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    rclpy.init()
    node = rclpy.create_node("test_publisher")
    qos = QoSProfile(history=HistoryPolicy.KEEP_ALL, depth=STREAM_DEPTH,  # as in lockstep
                     reliability=ReliabilityPolicy.RELIABLE)
    classes = {"sensor_msgs/msg/JointState": JointState,
               "trajectory_msgs/msg/JointTrajectory": JointTrajectory,
               "std_msgs/msg/Float64": Float64}
    publishers = {topic: node.create_publisher(classes[msgtype], topic, qos)
                  for topic, msgtype in TYPES.items()}
    deadline = time.monotonic() + 30.0
    while any(p.get_subscription_count() == 0 for p in publishers.values()):
        if time.monotonic() > deadline:
            raise SystemExit("no subscriber appeared")
        time.sleep(0.05)
    time.sleep(0.5)  # the subscriptions' reliable matching completes after the graph shows them
    t0 = time.monotonic()
    print(f"start {time.time_ns()}", flush=True)
    for k in range(count):
        if (now := time.monotonic()) < t0 + k / RATE:
            time.sleep(t0 + k / RATE - now)
        stamp = node.get_clock().now().to_msg()
        value = float(k)
        displacement = JointState(name=["stage"], position=[value])
        displacement.header.stamp = stamp
        publishers["/displacement"].publish(displacement)
        trajectory = JointTrajectory(joint_names=["stage"], points=[JointTrajectoryPoint(
            positions=[value], velocities=[2 * value], accelerations=[3 * value])])
        trajectory.header.stamp = stamp
        publishers["/reference"].publish(trajectory)
        publishers["/voltage_command"].publish(Float64(data=value))
        state = JointState(name=STATE_NAMES, position=[value + i for i in range(4)])
        state.header.stamp = stamp
        publishers["/controller_state"].publish(state)
    print(f"published {count}", flush=True)
    time.sleep(1.0)  # let reliable delivery finish before the publishers go away
    node.destroy_node()
    rclpy.shutdown()


@pytest.fixture
def ros_env() -> dict[str, str]:
    env = dict(os.environ)
    env.update(ROS_DOMAIN_ID=str(random.randint(100, 200)),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST",
               PYTHONPATH=os.pathsep.join(filter(None, [str(ROOT), env.get("PYTHONPATH")])))
    return env


def start_recorder(output: Path, env: dict[str, str], log: Path,
                   keep_all: bool = False) -> subprocess.Popen:
    """The recorder writing ``output``; ``keep_all``: as in lockstep (use_sim_time), its
    subscriptions keeping every message until it is written."""
    sim_time = ["-p", "use_sim_time:=true"] if keep_all else []
    with open(log, "w") as stream:
        return subprocess.Popen(
            [sys.executable, "-m", "piezo_control.ros.nodes.recorder", "--ros-args",
             "-p", f"output:={output}", *sim_time],
            env=env, stdout=stream, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def start_publisher(duration: float, env: dict[str, str]) -> tuple[subprocess.Popen, int]:
    """The publisher process and the wall time [ns] at which it started publishing."""
    process = subprocess.Popen([sys.executable, __file__, "publish", str(round(duration * RATE))],
                               env=env,
                               stdout=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
    line = process.stdout.readline()
    assert line.startswith("start "), f"publisher failed: {line!r}"
    return process, int(line.split()[1])


def finish_publisher(process: subprocess.Popen, timeout: float = 60.0) -> int:
    """Messages published per topic."""
    output, _ = process.communicate(timeout=timeout)
    assert process.returncode == 0
    return int(re.search(r"published (\d+)", output).group(1))


def mcap_counts(file: Path) -> dict[str, int]:
    counts: dict[str, int] = {}
    with open(file, "rb") as stream:
        reader = make_reader(stream)
        assert reader.get_header().profile == "ros2"
        for schema, channel, _ in reader.iter_messages():
            assert (schema.encoding, channel.message_encoding) == ("ros2msg", "cdr")
            assert schema.name == TYPES[channel.topic]
            counts[channel.topic] = counts.get(channel.topic, 0) + 1
    return counts


def check_contents(run: dict) -> dict[str, int]:
    """Message k of each topic carries the value k in every field, k = 0, 1, ... without a gap;
    returns the count per topic."""
    def ramp(values, scale: float = 1.0, offset: float = 0.0) -> bool:
        return values.tolist() == [scale * k + offset for k in range(len(values))]

    assert ramp(run["displacement"]["position"])
    assert ramp(run["reference"]["position"])
    assert ramp(run["reference"]["velocity"], 2.0)
    assert ramp(run["reference"]["acceleration"], 3.0)
    assert ramp(run["voltage_command"]["value"])
    for i, name in enumerate(STATE_NAMES):
        assert ramp(run["controller_state"][name], offset=float(i))
    stamps = run["displacement"]["stamp"]
    assert (stamps[1:] > stamps[:-1]).all()
    assert (run["displacement"]["log_time"] >= stamps).all()  # received after it was sent
    return {f"/{topic}": len(table["log_time"]) for topic, table in run.items()}


def test_records_everything_at_1khz(tmp_path: Path, ros_env: dict[str, str]) -> None:
    output = tmp_path / "run"
    recorder = start_recorder(output, ros_env, tmp_path / "recorder.log", keep_all=True)
    try:
        publisher, _ = start_publisher(3.0, ros_env)
        published = finish_publisher(publisher)
        time.sleep(0.5)  # settle: the last messages reach the recorder
    finally:
        assert stop(recorder, timeout=10.0) == 0
    log = (tmp_path / "recorder.log").read_text()
    printed = {topic: int(n) for topic, n in COUNT_LINE.findall(log)}
    assert published == 3.0 * RATE
    assert printed == dict.fromkeys(TYPES, published), log  # nothing lost
    assert is_complete(output / f"{output.name}_0.mcap")  # closed: it ends with its footer

    metadata = yaml.safe_load((output / METADATA_FILE).read_text())
    info = metadata["rosbag2_bagfile_information"]
    assert (info["version"], info["storage_identifier"]) == (9, "mcap")
    assert {t["topic_metadata"]["name"]: t["message_count"]
            for t in info["topics_with_message_count"]} == printed
    assert all(t["topic_metadata"]["type_description_hash"].startswith("RIHS01_")
               for t in info["topics_with_message_count"])

    with Reader(output) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == printed
        assert sum(1 for _ in reader.messages()) == 4 * published
        for connection in reader.connections:  # the stored definitions parse to the real types
            types = get_types_from_msg(connection.msgdef.data, connection.msgtype)
            jazzy = get_typestore(Stores.ROS2_JAZZY).fielddefs
            assert {name: types[name] for name in types} == {name: jazzy[name] for name in types}
    assert mcap_counts(output / f"{output.name}_0.mcap") == printed
    assert check_contents(load_run(output)) == printed


def test_sigkill_loses_at_most_the_last_second(tmp_path: Path, ros_env: dict[str, str]) -> None:
    """What the writer had flushed (every flush_period, 0.5 s) survives the kill: keeping all, the
    recorder is given every message, so the bag is a gapless prefix on any load. The 1 s bounds
    are live: they leave the recorder 0.5 s of stall past its flush period."""
    output = tmp_path / "killed"
    recorder = start_recorder(output, ros_env, tmp_path / "recorder.log", keep_all=True)
    try:
        publisher, started = start_publisher(4.0, ros_env)
        time.sleep(2.5)
        killed = time.time_ns()
        recorder.send_signal(signal.SIGKILL)
        recorder.wait()
        finish_publisher(publisher)
    finally:
        stop(recorder)

    mcap_file = output / f"{output.name}_0.mcap"
    assert not is_complete(mcap_file)
    # Readable as it is: metadata.yaml of the last flush, the intact chunks by a scan.
    written = yaml.safe_load((output / METADATA_FILE).read_text())
    flushed = {t["topic_metadata"]["name"]: t["message_count"]
               for t in written["rosbag2_bagfile_information"]["topics_with_message_count"]}
    survived = check_contents(load_run(output))  # a gapless prefix of what was published
    run = load_run(output)
    for topic in TYPES:
        lost = killed - run[topic.lstrip("/")]["log_time"][-1]
        assert lost <= 1_000_000_000, f"{topic}: lost {lost / 1e9:.2f} s"
        assert flushed[topic] <= survived[topic]
        assert survived[topic] >= (killed - started) / 1e9 * RATE - RATE

    repaired = subprocess.run([sys.executable, "-m", "piezo_control.cli", "bag", "repair",
                               str(output)], capture_output=True, text=True, env=ros_env,
                              timeout=60)
    assert repaired.returncode == 0, repaired.stdout + repaired.stderr
    counts = {topic: int(n) for topic, n in COUNT_LINE.findall(repaired.stdout)}
    assert is_complete(mcap_file)
    assert counts == survived
    with Reader(output) as reader:
        assert {c.topic: c.msgcount for c in reader.connections} == counts
    assert mcap_counts(mcap_file) == counts
    assert check_contents(load_run(output)) == survived


def param_set(value: str, env: dict[str, str]) -> subprocess.CompletedProcess:
    """`piezo param set /recorder output VALUE`, as a user would (ros2 param set)."""
    return subprocess.run([sys.executable, "-m", "piezo_control.cli", "param", "set",
                           "/recorder", "output", value], capture_output=True, text=True,
                          env=env, timeout=60, stdin=subprocess.DEVNULL)


def test_a_new_output_closes_the_bag_and_records_on_in_the_next(
        tmp_path: Path, ros_env: dict[str, str]) -> None:
    first, second = tmp_path / "first", tmp_path / "second"
    recorder = start_recorder(first, ros_env, tmp_path / "recorder.log", keep_all=True)
    try:
        publisher, _ = start_publisher(6.0, ros_env)  # the two CLI calls take 1-3 s each
        time.sleep(1.0)
        switched = param_set(str(second), ros_env)
        assert switched.returncode == 0, switched.stdout + switched.stderr
        refused = param_set(str(first), ros_env)  # exists: refused, recording goes on
        assert refused.returncode != 0 and "exists" in refused.stdout + refused.stderr
        published = finish_publisher(publisher)
        time.sleep(0.5)
    finally:
        assert stop(recorder, timeout=10.0) == 0
    assert published == 6.0 * RATE
    assert is_complete(first / "first_0.mcap")  # closed at the switch, before the stop
    before = check_contents(load_run(first))
    after = load_run(second)
    for topic in TYPES:
        assert before[topic] + len(after[topic.lstrip("/")]["log_time"]) == published, topic
    assert after["voltage_command"]["value"].tolist() == [  # gapless: on where it stopped
        float(k) for k in range(before["/voltage_command"], published)]
    assert {t: n for t, n in COUNT_LINE.findall((tmp_path / "recorder.log").read_text())} == {
        t: str(published - before[t]) for t in TYPES}  # the last bag's counts, printed at stop


if __name__ == "__main__" and sys.argv[1:2] == ["publish"]:
    publish(int(sys.argv[2]))
