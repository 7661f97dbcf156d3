"""Runs as rosbag2 bags and back: an offline run is written with the same topics and types the
nodes publish, so one analysis reads bags from the core, from our recorder and from
`ros2 bag record` alike. No rclpy: messages are serialised with rosbags' Jazzy types.
"""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np

from piezo_control.bag import JOINT, BagWriter, load_run
from piezo_control.simulation import Run

TYPES = {
    "displacement": "sensor_msgs/msg/JointState",
    "reference": "trajectory_msgs/msg/JointTrajectory",
    "voltage_command": "std_msgs/msg/Float64",
    "controller_state": "sensor_msgs/msg/JointState",
}


def write_run(run: Run, path: str | os.PathLike[str], namespace: str = "/") -> Path:
    """Write ``run`` as a bag; times are the run's sample instants from 0 (sim time)."""
    from rosbags.typesys import Stores, get_typestore

    store = get_typestore(Stores.ROS2_JAZZY)
    joint_state = store.types["sensor_msgs/msg/JointState"]
    header = store.types["std_msgs/msg/Header"]
    stamp_type = store.types["builtin_interfaces/msg/Time"]
    duration_type = store.types["builtin_interfaces/msg/Duration"]
    trajectory = store.types["trajectory_msgs/msg/JointTrajectory"]
    point_type = store.types["trajectory_msgs/msg/JointTrajectoryPoint"]
    float64 = store.types["std_msgs/msg/Float64"]
    empty = np.zeros(0)
    prefix = namespace.rstrip("/") + "/"
    closed_loop = bool(run.state)
    topics = [t for t in TYPES if closed_loop or t in ("displacement", "voltage_command")]
    with BagWriter(path) as bag:
        for topic in topics:
            bag.add_topic(prefix + topic, TYPES[topic])
        for k, t in enumerate(run.time):
            ns = int(round(t * 1e9))
            stamp = header(stamp=stamp_type(sec=ns // 10**9, nanosec=ns % 10**9), frame_id=JOINT)
            messages = {
                "displacement": joint_state(header=stamp, name=[JOINT],
                                            position=np.array([run.displacement[k]]),
                                            velocity=empty, effort=empty),
                "voltage_command": float64(data=float(run.command[k])),
            }
            if closed_loop:
                state = run.state
                messages["reference"] = trajectory(header=stamp, joint_names=[JOINT], points=[
                    point_type(positions=np.array([run.reference[k]]),
                               velocities=np.array([state["reference_velocity"][k]]),
                               accelerations=np.array([state["reference_acceleration"][k]]),
                               effort=empty,
                               time_from_start=duration_type(sec=ns // 10**9,
                                                             nanosec=ns % 10**9))])
                messages["controller_state"] = joint_state(
                    header=stamp, name=list(state),
                    position=np.array([state[name][k] for name in state]),
                    velocity=empty, effort=empty)
            for topic in topics:
                bag.write(prefix + topic, store.serialize_cdr(messages[topic], TYPES[topic]), ns)
    return Path(path)


def read_run(path: str | os.PathLike[str], namespace: str = "/") -> Run:
    """The per-sample signals of a bag, from controller_state when the loop was closed, else
    from displacement with the command in force at each sample (open loop). Time starts at 0."""
    tables = load_run(path, namespace)
    state = tables["controller_state"]
    if state:
        stamps = state["stamp"]
        fields = {k: v for k, v in state.items() if k not in ("log_time", "stamp")}
        return Run(time=(stamps - stamps[0]) * 1e-9, reference=fields["reference"],
                   displacement=fields["displacement"], command=fields["command"],
                   load_force=np.full(stamps.size, np.nan), state=fields)
    samples, commands = tables["displacement"], tables["voltage_command"]
    stamps = samples["stamp"]
    # The command held over [t_k, t_k+1) is the last one logged at or before the sample.
    index = np.searchsorted(commands["log_time"], samples["log_time"], side="right") - 1
    command = np.where(index >= 0, commands["value"][np.maximum(index, 0)], np.nan)
    return Run(time=(stamps - stamps[0]) * 1e-9, reference=np.full(stamps.size, np.nan),
               displacement=samples["position"], command=command,
               load_force=np.full(stamps.size, np.nan))
