"""piezo_control.bags.cdr against the two serializers it stands in for: rclpy's (what the nodes'
peers send) and rosbags' (exact bytes, zero padding, and big-endian CDR)."""

from __future__ import annotations

import array
import math
from typing import Any

import numpy as np
import pytest
from builtin_interfaces.msg import Duration, Time
from hypothesis import given
from hypothesis import strategies as st
from rclpy.serialization import serialize_message as serialize
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

from piezo_control.bags import cdr

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

numbers = st.floats(allow_nan=False, width=64)
# ROS strings: UTF-8 and NUL-terminated
ros_text = st.text(st.characters(blacklist_characters="\x00", blacklist_categories=("Cs",)),
                   max_size=12)
names = st.lists(ros_text, max_size=4)
stamps = st.integers(min_value=-(2**31) * cdr.NS_PER_S, max_value=(2**31 - 1) * cdr.NS_PER_S)


def ros_time(ns: int) -> Time:
    sec, nanosec = divmod(ns, cdr.NS_PER_S)
    return Time(sec=sec, nanosec=nanosec)


def to_rosbags(msg: Any) -> Any:
    """The rosbags message equal to an rclpy one."""
    values = {}
    for field in msg.get_fields_and_field_types():
        value = getattr(msg, field)
        if hasattr(value, "get_fields_and_field_types"):
            value = to_rosbags(value)
        elif isinstance(value, array.array):
            value = np.array(value, dtype=np.float64)
        elif isinstance(value, list) and value and hasattr(value[0], "get_fields_and_field_types"):
            value = [to_rosbags(item) for item in value]
        values[field] = value
    return TYPESTORE.types[f"{type(msg).__module__.split('.')[0]}/msg/{type(msg).__name__}"](
        **values)


def rosbags_bytes(msgtype: str, msg: Any, little_endian: bool = True) -> bytes:
    """``msg`` (an rclpy message) as rosbags serializes it: exact size, zero padding.
    (rclpy's serialize_message can leave bytes of its buffer after the message.)"""
    return bytes(TYPESTORE.serialize_cdr(to_rosbags(msg), msgtype, little_endian=little_endian))


@given(numbers)
def test_float64_both_ways(value: float) -> None:
    assert cdr.parse_float64(serialize(Float64(data=value))) == value
    assert cdr.pack_float64(value) == rosbags_bytes("std_msgs/msg/Float64", Float64(data=value))


@given(stamps)
def test_clock_parses(ns: int) -> None:
    assert cdr.parse_clock(serialize(Clock(clock=ros_time(ns)))) == ns


@given(stamps, names, ros_text, st.data())
def test_joint_state_both_ways(ns: int, joints: list[str], frame: str, data: st.DataObject
                               ) -> None:
    positions = data.draw(st.lists(numbers, min_size=len(joints), max_size=len(joints)))
    msg = JointState(name=joints, position=positions,
                     velocity=data.draw(st.lists(numbers, max_size=3)),
                     effort=data.draw(st.lists(numbers, max_size=3)))
    msg.header.stamp, msg.header.frame_id = ros_time(ns), frame
    for encoded in (serialize(msg), rosbags_bytes("sensor_msgs/msg/JointState", msg, False)):
        assert cdr.parse_joint_state(encoded) == (ns, joints, tuple(positions))
    plain = JointState(name=joints, position=positions)
    plain.header = msg.header
    assert (cdr.JointStateWriter(joints, frame).pack(ns, positions)
            == rosbags_bytes("sensor_msgs/msg/JointState", plain))
    plain.effort = list(msg.effort)  # the plant's: the command it held
    assert (cdr.JointStateWriter(joints, frame, len(msg.effort)).pack(ns, positions, msg.effort)
            == rosbags_bytes("sensor_msgs/msg/JointState", plain))


@given(stamps, names, st.integers(min_value=0, max_value=10**12), st.data())
def test_trajectory_point_both_ways(ns: int, joints: list[str], from_start: int,
                                    data: st.DataObject) -> None:
    fields = [data.draw(st.lists(numbers, min_size=len(joints), max_size=len(joints)))
              for _ in range(3)]
    sec, nanosec = divmod(from_start, cdr.NS_PER_S)
    point = JointTrajectoryPoint(positions=fields[0], velocities=fields[1],
                                 accelerations=fields[2],
                                 time_from_start=Duration(sec=sec, nanosec=nanosec))
    msg = JointTrajectory(joint_names=joints, points=[point])
    msg.header.stamp = ros_time(ns)
    encoded = serialize(msg)
    assert cdr.parse_trajectory_point(encoded) == (ns, joints, tuple(map(tuple, fields)))
    assert (cdr.TrajectoryPointWriter(joints).pack(ns, *fields, from_start)
            == rosbags_bytes("trajectory_msgs/msg/JointTrajectory", msg))


@given(stamps, ros_text, st.lists(st.tuples(st.integers(min_value=1, max_value=10**9), numbers),
                                   min_size=1, max_size=25))
def test_command_forecast_both_ways(ns: int, joint: str, points: list[tuple[int, float]]) -> None:
    offsets, commands = [offset for offset, _ in points], [command for _, command in points]
    msg = JointTrajectory(joint_names=[joint], points=[
        JointTrajectoryPoint(effort=[command], time_from_start=Duration(
            sec=offset // cdr.NS_PER_S, nanosec=offset % cdr.NS_PER_S))
        for offset, command in points])
    msg.header.stamp = ros_time(ns)
    assert cdr.parse_command_forecast(serialize(msg)) == (ns, [joint], offsets, commands)
    assert cdr.parse_stamp(serialize(msg)) == ns
    assert (cdr.CommandForecastWriter([joint], len(points)).pack(ns, offsets, commands)
            == rosbags_bytes("trajectory_msgs/msg/JointTrajectory", msg))


def test_a_forecast_point_without_effort_is_refused() -> None:
    msg = JointTrajectory(joint_names=["stage"], points=[JointTrajectoryPoint(positions=[1.0])])
    with pytest.raises(cdr.CdrError, match="without effort"):
        cdr.parse_command_forecast(serialize(msg))


def test_trajectory_without_points_has_no_point() -> None:
    assert cdr.parse_trajectory_point(serialize(JointTrajectory(joint_names=["stage"]))) == (
        0, ["stage"], ())


def test_non_finite_numbers_pass_through_for_the_nodes_to_drop() -> None:
    values = cdr.parse_joint_state(cdr.JointStateWriter(["stage"]).pack(0, [math.nan]))[2]
    assert math.isnan(values[0])


@given(st.binary(max_size=80))
def test_any_bytes_parse_or_raise_cdr_error(data: bytes) -> None:
    for parse in (cdr.parse_float64, cdr.parse_clock, cdr.parse_joint_state,
                  cdr.parse_trajectory_point, cdr.parse_command_forecast):
        try:
            parse(data)
        except cdr.CdrError:
            pass


@pytest.mark.parametrize("cut", [0, 3, 5, 20, 33, 40, 51])
def test_truncated_joint_state_is_refused(cut: int) -> None:
    whole = cdr.JointStateWriter(["stage"], "stage").pack(7, [1.0])
    assert cdr.parse_joint_state(whole)[0] == 7
    with pytest.raises(cdr.CdrError):
        cdr.parse_joint_state(whole[:cut])


def test_other_encapsulations_are_refused() -> None:
    xcdr2 = b"\x00\x07\x00\x00" + cdr.pack_float64(1.0)[4:]
    with pytest.raises(cdr.CdrError, match="not plain CDR"):
        cdr.parse_float64(xcdr2)


def test_another_encapsulation_is_read_through_rclpy_first() -> None:
    """What a node does with it (ros/messages.read_raw): rclpy re-encodes it as plain CDR for
    the parser; bytes neither reads are a CdrError, which the node counts as malformed."""
    from piezo_control.ros.messages import read_raw

    xcdr2 = b"\x00\x07\x00\x00" + cdr.pack_float64(2.5)[4:]
    assert read_raw(xcdr2, cdr.parse_float64, Float64) == 2.5
    with pytest.raises(cdr.CdrError, match="no JointState"):
        read_raw(b"garbage!", cdr.parse_joint_state, JointState)
