"""bags: the vectorised decoding of fixed-layout topics against rosbags, message by message;
write_run's filled-in templates against rosbags' serialization; BagWriter's metadata."""

import shutil

import numpy as np
import pytest
import yaml
from rosbags.typesys import Stores, get_typestore

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags import reader
from piezo_control.bags.layout import cdr_layout, fixed_layout
from piezo_control.bags.repair import is_complete
from piezo_control.bags.runs import write_run
from piezo_control.bags.writer import (
    METADATA_FILE,
    BagWriter,
    _yaml_text,
    format_qos,
)
from piezo_control.cli.main import main as piezo
from piezo_control.params.interface import TOPIC_TYPES
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

STORE = get_typestore(Stores.ROS2_JAZZY)
PI = {"mode": "pi", "kp": 12501.0, "ki": 4.167e6, "voltage_min": -7.5, "voltage_max": 7.5}


@pytest.fixture(scope="module")
def closed_run():
    return simulate(Scenario(PX300, PI, Waveform("square", 25e-6, 25e-6, 4.0), 0.5))


@pytest.fixture(scope="module")
def open_run():
    return simulate(Scenario(PX300, None, Waveform("sine", 5.0, 0.0, 4.0), 0.25))


def by_topic(path):
    """topic name -> (msgtype, log times, CDR messages), as load_run groups them."""
    grouped = {}
    for topic, msgtype, log_time, data in reader.read_bag(path):
        _, times, messages = grouped.setdefault(topic.lstrip("/"), (msgtype, [], []))
        times.append(log_time)
        messages.append(data)
    return grouped


def assert_same_tables(got, expected):
    assert list(got) == list(expected)  # the same columns in the same order
    for key in expected:
        assert got[key].dtype == expected[key].dtype, key
        assert np.array_equal(got[key], expected[key], equal_nan=True), key


@pytest.mark.parametrize("run_name", ["closed_run", "open_run"])
def test_vectorised_decoding_equals_rosbags_on_the_package_bags(run_name, request, tmp_path):
    path = write_run(request.getfixturevalue(run_name), tmp_path / run_name)
    tables = reader.load_run(path)
    grouped = by_topic(path)
    assert set(grouped) == {name for name, table in tables.items() if table}
    for name, (msgtype, times, messages) in grouped.items():
        assert fixed_layout(STORE.fielddefs, msgtype, messages) is not None, name
        expected = reader.decode_each(STORE, name, msgtype, times, messages)
        assert_same_tables(reader.decode_topic(STORE, name, msgtype, times, messages), expected)
        assert_same_tables(tables[name], expected)


def joint_state(names, positions, sec=1, nanosec=5):
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id="stage")
    msg = types["sensor_msgs/msg/JointState"](
        header=header, name=names, position=np.array(positions, dtype=float),
        velocity=np.zeros(0), effort=np.zeros(0))
    return bytes(STORE.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def test_messages_of_differing_layouts_are_decoded_one_by_one(tmp_path):
    # A recording where another joint appears (same size, other names: only the structure
    # check tells) and the controller's field list grows (another size).
    displacement = [joint_state(["stage"], [1e-6]), joint_state(["xyzab", "stage"], [7.0, 2e-6]),
                    joint_state(["stage", "xyzab"], [3e-6, 7.0])]
    same_size = [joint_state(["stage"], [1.0]), joint_state(["stagf"], [2.0])]
    state = [joint_state(["reference", "command"], [1.0, 2.0]),
             joint_state(["reference", "command", "ke_hat"], [3.0, 4.0, 5.0])]
    msgtype = "sensor_msgs/msg/JointState"
    for messages in (displacement, same_size, state):
        assert fixed_layout(STORE.fielddefs, msgtype, messages) is None
    with BagWriter(tmp_path / "mixed") as writer:
        for topic, messages in (("/displacement", displacement), ("/controller_state", state)):
            writer.add_topic(topic, msgtype)
            for k, data in enumerate(messages):
                writer.write(topic, data, 1000 + k)
    tables = reader.load_run(tmp_path / "mixed")
    assert tables["displacement"]["position"].tolist() == [1e-6, 2e-6, 3e-6]  # the stage's
    other = reader.load_run(tmp_path / "mixed", joint="xyzab")["displacement"]["position"]
    assert other.tolist() == [1e-6, 7.0, 7.0]  # xyzab's where it is, else the first joint's
    for name, (msgtype, times, messages) in by_topic(tmp_path / "mixed").items():
        assert_same_tables(tables[name], reader.decode_each(STORE, name, msgtype, times, messages))


def test_the_layout_of_a_message_rosbags_would_not_read_whole_is_none():
    data = joint_state(["stage"], [1.0])
    fielddefs, msgtype = STORE.fielddefs, "sensor_msgs/msg/JointState"
    assert cdr_layout(fielddefs, msgtype, data) is not None
    assert cdr_layout(fielddefs, msgtype, data[:-9]) is None  # truncated
    assert cdr_layout(fielddefs, msgtype, data + bytes(8)) is None  # trailing bytes
    assert cdr_layout(fielddefs, msgtype, b"\x00\x00" + data[2:]) is None  # big-endian


def test_layout_offsets_follow_cdr_alignment():
    # an empty sequence's data is not aligned: effort's count follows velocity's directly
    layout = cdr_layout(STORE.fielddefs, "sensor_msgs/msg/JointState",
                        joint_state(["stage"], [1.5], sec=-2, nanosec=7))
    rows = np.frombuffer(joint_state(["stage"], [1.5], sec=-2, nanosec=7), np.uint8)[None, :]
    assert layout.column(rows, ("header", "stamp", "sec")).tolist() == [[-2]]
    assert layout.column(rows, ("header", "stamp", "nanosec")).tolist() == [[7]]
    assert layout.column(rows, ("position",)).tolist() == [[1.5]]
    assert layout.numbers[("velocity",)][2] == 0 and layout.numbers[("effort",)][2] == 0


@pytest.mark.parametrize("run_name", ["closed_run", "open_run"])
def test_write_run_writes_what_rosbags_serializes(run_name, request, tmp_path):
    run = request.getfixturevalue(run_name)
    path = write_run(run, tmp_path / run_name)
    stamps = [int(round(t * 1e9)) for t in run.time]
    for name, (msgtype, times, messages) in by_topic(path).items():
        assert msgtype == TOPIC_TYPES[name] and times == stamps
        for k, data in enumerate(messages):
            msg = STORE.deserialize_cdr(data, msgtype)
            assert bytes(STORE.serialize_cdr(msg, msgtype)) == data  # rosbags' own bytes
            if name == "voltage_command":
                assert msg.data == run.command[k]
                continue
            assert _stamp(msg.header.stamp) == stamps[k] and msg.header.frame_id == "stage"
            if name == "displacement":
                assert msg.name == ["stage"] and msg.position.tolist() == [run.displacement[k]]
            elif name == "controller_state":
                assert msg.name == list(run.state)
                assert msg.position.tolist() == [run.state[f][k] for f in run.state]
            else:
                point = msg.points[0]
                assert msg.joint_names == ["stage"] and len(msg.points) == 1
                assert (point.positions.tolist(), point.velocities.tolist(),
                        point.accelerations.tolist()) == (
                    [run.reference[k]], [run.state["reference_velocity"][k]],
                    [run.state["reference_acceleration"][k]])
                assert _stamp(point.time_from_start) == stamps[k]


def test_write_run_names_the_joint_it_is_given(open_run, tmp_path):
    msgtype, _, messages = by_topic(write_run(open_run, tmp_path / "x", joint="x_axis"))[
        "displacement"]
    msg = STORE.deserialize_cdr(messages[0], msgtype)
    assert msg.name == ["x_axis"] and msg.header.frame_id == "x_axis"


def _stamp(time):
    return time.sec * 1_000_000_000 + time.nanosec


def test_metadata_text_filled_into_its_template_is_the_yaml_dump(tmp_path):
    writer = BagWriter(tmp_path / "template")
    for topic in ("/displacement", "/reference"):  # the second one changes the template
        writer.add_topic(topic, "sensor_msgs/msg/JointState")
        # the duration then reads as the first topic's placeholder: filled in once, not twice
        for stamp in (0, 7 * 10**18 + 3):
            writer.write(topic, joint_state(["stage"], [1.0]), stamp)
            writer.flush()
            assert writer._metadata_text() == _yaml_text(writer._metadata())
    writer.close()


def test_metadata_yaml_holds_the_writers_metadata(tmp_path):
    profiles = [{"history": 3, "depth": 0, "reliability": 1, "durability": 2,
                 "deadline": {"sec": 9223372036, "nsec": 854775807},
                 "avoid_ros_namespace_conventions": False}]
    qos = format_qos(profiles)
    assert yaml.safe_load(qos) == profiles
    writer = BagWriter(tmp_path / "meta")
    writer.add_topic("/displacement", "sensor_msgs/msg/JointState", qos, "RIHS01_" + "0" * 64)
    writer.write("/displacement", joint_state(["stage"], [1.0]), 5)
    writer.flush()
    assert yaml.safe_load((tmp_path / "meta" / METADATA_FILE).read_text()) == (
        writer._metadata())
    writer.close()
    assert yaml.safe_load((tmp_path / "meta" / METADATA_FILE).read_text()) == (
        writer._metadata())


def test_the_mcap_file_passes_mcaps_checks_with_every_message_indexed(tmp_path):
    """Chunks flushed by size, two channels interleaved: mcap's reader checks every CRC, finds
    each message through the chunk and message indexes, and the summary counts them."""
    from mcap.reader import make_reader
    from mcap.stream_reader import StreamReader

    written = []
    with BagWriter(tmp_path / "bag", chunk_size=2000, flush_period=float("inf")) as writer:
        writer.add_topic("/a", "sensor_msgs/msg/JointState")
        writer.add_topic("/b", "std_msgs/msg/Float64")
        for k in range(300):
            topic, data = ("/a", joint_state(["stage"], [float(k)], sec=k)) if k % 3 else (
                "/b", bytes(4) + float(k).hex().encode()[:8])
            writer.write(topic, data, 1000 + k, 2000 + k)
            written.append((topic, 1000 + k, 2000 + k, data))
    with open(tmp_path / "bag" / "bag_0.mcap", "rb") as stream:
        assert sum(1 for _ in StreamReader(stream, validate_crcs=True).records) > 300
        stream.seek(0)
        mcap = make_reader(stream, validate_crcs=True)
        assert [(channel.topic, message.log_time, message.publish_time, message.data)
                for _, channel, message in mcap.iter_messages()] == written
        summary = mcap.get_summary()
    assert summary.statistics.message_count == 300 and len(summary.chunk_indexes) > 10
    assert summary.statistics.channel_message_counts == {1: 200, 2: 100}
    assert (summary.statistics.message_start_time, summary.statistics.message_end_time) == (
        1000, 1299)


def test_a_killed_writers_bag_reads_to_its_last_flush_and_piezo_bag_repair_completes_it(
        tmp_path, capsys):
    bag, killed = tmp_path / "bag", tmp_path / "killed"
    with BagWriter(bag, chunk_size=10**9, flush_period=float("inf")) as writer:
        writer.add_topic("/displacement", "sensor_msgs/msg/JointState")
        for k in range(300):
            writer.write("/displacement", joint_state(["stage"], [float(k)], sec=k), k)
            if k in (99, 199):
                writer.flush()
            if k == 199:
                shutil.copytree(bag, killed)  # what a SIGKILL would leave now
    mcap_file = killed / "bag_0.mcap"
    assert is_complete(bag / "bag_0.mcap") and not is_complete(mcap_file)
    metadata = yaml.safe_load((killed / METADATA_FILE).read_text())
    assert metadata["rosbag2_bagfile_information"]["message_count"] == 200
    assert reader.load_run(killed)["displacement"]["position"].tolist() == list(range(200))

    assert piezo(["bag", "repair", str(killed)]) == 0
    assert "/displacement: 200" in capsys.readouterr().out
    assert is_complete(mcap_file)
    assert reader.load_run(killed)["displacement"]["position"].tolist() == list(range(200))
    assert yaml.safe_load((killed / METADATA_FILE).read_text()) == metadata
