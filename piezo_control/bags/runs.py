"""Runs as rosbag2 bags and back: an offline run is written with the same topics and types the
nodes publish, so one analysis reads bags from the core, from our recorder and from
`ros2 bag record` alike. No rclpy: messages are serialised with rosbags' Jazzy types.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.analysis.simulation import Run
from piezo_control.bags.layout import FieldPath, cdr_layout, time_values
from piezo_control.bags.reader import load_run
from piezo_control.bags.writer import BagWriter
from piezo_control.params.interface import (
    CONTROLLER_STATE,
    DISPLACEMENT,
    JOINT,
    REFERENCE,
    TOPIC_TYPES,
    VOLTAGE_COMMAND,
)

# [periods] a plant further behind skips the ticks it missed, less it publishes every one
# (piezo_control.ros.executor.MAX_LAG): a shorter gap in the stamps is samples the bag lost
PLANT_SKIP = 50


def write_run(run: Run, path: str | os.PathLike[str], namespace: str = "/",
              joint: str = JOINT) -> Path:
    """Write ``run`` as a bag of ``joint``; times are the run's sample instants from 0 (sim time).

    Every message of a topic has one layout (one joint, the same field names), so each topic is
    serialized once by rosbags and its numbers are then filled in for all samples at once.

    Parameters
    ----------
    run : Run
        Its signals (SI units); open loop without a state: displacement and voltage_command
        only.
    path : str or os.PathLike
        The bag directory, new or empty.
    namespace : str, optional
        The topics' namespace; ``/`` by default.
    joint : str, optional
        The joint's name; JOINT by default.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    prefix = namespace.rstrip("/") + "/"
    closed_loop = bool(run.state)
    # open loop: the plant's samples and the commands, no reference or controller state
    topics = [t for t in TOPIC_TYPES if closed_loop or t in (DISPLACEMENT, VOLTAGE_COMMAND)]
    stamps = np.round(np.asarray(run.time) * 1e9).astype(np.int64)
    stamp = time_values(("header", "stamp"), stamps)
    fields: dict[str, dict[FieldPath, np.ndarray]] = {
        # effort: the command held over the step that ended at the sample, as the plant says
        DISPLACEMENT: {**stamp, ("position",): run.displacement,
                       ("effort",): np.concatenate([[0.0], run.command[:-1]])},
        VOLTAGE_COMMAND: {("data",): run.command},
    }
    if closed_loop:
        point = ("points", 0)
        fields[REFERENCE] = {
            **stamp, (*point, "positions"): run.reference,
            (*point, "velocities"): run.state["reference_velocity"],
            (*point, "accelerations"): run.state["reference_acceleration"],
            **time_values((*point, "time_from_start"), stamps)}
        fields[CONTROLLER_STATE] = {
            **stamp, ("position",): np.column_stack(list(run.state.values()))}
    messages = {topic: _serialized(store, TOPIC_TYPES[topic],
                                   _template(store, topic, run, joint), stamps.size,
                                   fields[topic]) for topic in topics}
    with BagWriter(path) as bag:
        for topic in topics:
            bag.add_topic(prefix + topic, TOPIC_TYPES[topic])
        for k, ns in enumerate(stamps.tolist()):
            for topic in topics:
                bag.write(prefix + topic, messages[topic][k], ns)
    return Path(path)


def _template(store: Any, topic: str, run: Run, joint: str) -> Any:
    """A message of the topic with the run's names and array lengths and zero numbers."""
    types = store.types
    one, empty = np.zeros(1), np.zeros(0)
    header = types["std_msgs/msg/Header"](
        stamp=types["builtin_interfaces/msg/Time"](sec=0, nanosec=0), frame_id=joint)
    if topic == DISPLACEMENT:
        return types[TOPIC_TYPES[topic]](header=header, name=[joint], position=one, velocity=empty,
                                         effort=one)
    if topic == VOLTAGE_COMMAND:
        return types[TOPIC_TYPES[topic]](data=0.0)
    if topic == REFERENCE:
        point = types["trajectory_msgs/msg/JointTrajectoryPoint"](
            positions=one, velocities=one, accelerations=one, effort=empty,
            time_from_start=types["builtin_interfaces/msg/Duration"](sec=0, nanosec=0))
        return types[TOPIC_TYPES[topic]](header=header, joint_names=[joint], points=[point])
    return types[TOPIC_TYPES[topic]](header=header, name=list(run.state),
                                     position=np.zeros(len(run.state)), velocity=empty,
                                     effort=empty)


def _serialized(store: Any, msgtype: str, template: Any, count: int,
                fields: dict[FieldPath, np.ndarray]) -> list[bytes]:
    """count messages: the template as rosbags serializes it, with the fields' k-th values."""
    data = bytes(store.serialize_cdr(template, msgtype))
    layout = cdr_layout(store.fielddefs, msgtype, data)
    assert layout is not None, msgtype  # rosbags' own CDR of a type it knows
    rows = np.tile(np.frombuffer(data, np.uint8), (count, 1))
    for path, values in fields.items():
        layout.fill(rows, path, values)
    return [row.tobytes() for row in rows]


def read_run(path: str | os.PathLike[str], namespace: str = "/", joint: str = JOINT) -> Run:
    """The per-sample signals of a bag, from controller_state when the loop was closed, else
    from ``joint``'s displacement with the command held over the step after each sample (open
    loop): from the next sample's effort where the plant gives it (the last sample's then NaN),
    else the command logged before the next sample. Time starts at 0. A closed loop's ``held``
    is that effort too, beside the command the controller sent.

    Parameters
    ----------
    path : str or os.PathLike
        A bag directory, or a single .mcap/.db3 file.
    namespace : str, optional
        The loop's namespace; ``/`` by default.
    joint : str, optional
        The joint read; JOINT by default.

    Returns
    -------
    Run
        Its load_force NaN (a bag does not hold it).

    Raises
    ------
    ValueError
        Neither controller_state nor displacement and voltage_command under the namespace.
    """
    tables = load_run(path, namespace, joint)
    state, samples = tables[CONTROLLER_STATE], tables[DISPLACEMENT]
    commands = tables[VOLTAGE_COMMAND]
    if state:
        stamps = state["stamp"]
        fields = {k: v for k, v in state.items() if k not in ("log_time", "stamp")}
        return Run(time=(stamps - stamps[0]) * 1e-9, reference=fields["reference"],
                   displacement=fields["displacement"], command=fields["command"],
                   load_force=np.full(stamps.size, np.nan), state=fields,
                   held=_held_after(stamps, samples))
    if not samples or not commands:
        raise ValueError(f"{path}: no {CONTROLLER_STATE} nor {DISPLACEMENT} and {VOLTAGE_COMMAND}"
                         f" messages under namespace {namespace}")
    stamps = samples["stamp"]
    if "effort" in samples:  # the plant's own word: the command held over each step
        command = _held_after(stamps, samples)
    else:
        # The command held over [t_k, t_k+1) answers sample k: the last one logged before
        # sample k+1 (a recorder logs it after sample k). Through the nodes in real time this
        # can be wrong where a command came late: the recorder heard it in time, the plant
        # did not and held the one before.
        following = np.append(samples["log_time"][1:], np.iinfo(np.int64).max)
        index = np.searchsorted(commands["log_time"], following, side="left") - 1
        command = np.where(index >= 0, commands["value"][np.maximum(index, 0)], np.nan)
    return Run(time=(stamps - stamps[0]) * 1e-9, reference=np.full(stamps.size, np.nan),
               displacement=samples["position"], command=command,
               load_force=np.full(stamps.size, np.nan))


def _held_after(stamps: np.ndarray, samples: dict[str, np.ndarray]) -> np.ndarray | None:
    """The command the plant held over the step after each stamp: the effort of the plant's
    next sample (NaN where that one is not in the bag: the sample after it in the bag held the
    command of a later step); None without efforts.

    The plant stamps t0 + k T and publishes every k but when it skips ticks (over PLANT_SKIP
    periods behind: its stage then takes one step to the next sample, under the command after
    this one): the next sample in the bag is the plant's next if it is one period on or more
    than PLANT_SKIP on. The period is the median step of the stamps."""
    if "effort" not in samples:
        return None
    sample_stamps, last = samples["stamp"], samples["stamp"].size - 1
    if last < 1:
        return np.full(stamps.size, np.nan)
    period = float(np.median(np.diff(sample_stamps)))
    at = np.minimum(np.searchsorted(sample_stamps, stamps), last)  # the sample of each stamp
    after = np.minimum(at + 1, last)
    steps = np.round((sample_stamps[after] - sample_stamps[at]) / period)  # [periods] to it
    found = ((sample_stamps[at] == stamps) & (at < last)  # ... and the plant's next after it
             & ((steps == 1) | (steps > PLANT_SKIP)))
    return np.where(found, samples["effort"][after], np.nan)
