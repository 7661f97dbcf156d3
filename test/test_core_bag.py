"""bag.py's BagWriter metadata, written with libyaml where PyYAML has it."""

import numpy as np
import pytest
import yaml

pytest.importorskip("rosbags")

from rosbags.typesys import Stores, get_typestore  # noqa: E402

from piezo_control import bag  # noqa: E402

STORE = get_typestore(Stores.ROS2_JAZZY)


def joint_state(names, positions, sec=1, nanosec=5):
    types = STORE.types
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=sec, nanosec=nanosec), frame_id="stage")
    msg = types["sensor_msgs/msg/JointState"](
        header=header, name=names, position=np.array(positions, dtype=float),
        velocity=np.zeros(0), effort=np.zeros(0))
    return bytes(STORE.serialize_cdr(msg, "sensor_msgs/msg/JointState"))


def test_metadata_yaml_holds_the_writers_metadata(tmp_path):
    profiles = [{"history": 3, "depth": 0, "reliability": 1, "durability": 2,
                 "deadline": {"sec": 9223372036, "nsec": 854775807},
                 "avoid_ros_namespace_conventions": False}]
    qos = bag.format_qos(profiles)
    assert yaml.safe_load(qos) == profiles
    writer = bag.BagWriter(tmp_path / "meta")
    writer.add_topic("/displacement", "sensor_msgs/msg/JointState", qos, "RIHS01_" + "0" * 64)
    writer.write("/displacement", joint_state(["stage"], [1.0]), 5)
    writer.flush()
    assert yaml.safe_load((tmp_path / "meta" / bag.METADATA_FILE).read_text()) == (
        writer._metadata())
    writer.close()
    assert yaml.safe_load((tmp_path / "meta" / bag.METADATA_FILE).read_text()) == (
        writer._metadata())
