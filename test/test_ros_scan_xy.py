"""An XY loop over DDS: the plant of px300_xy (one displacement of joints x and y) and the
controller of both joints (commands together on voltage_commands), a circle of references the
test publishes naming both joints."""

from __future__ import annotations

import math

import numpy as np
from ros_helpers import ROOT, STARTUP_TIMEOUT, TopicLog, stop_all

RADIUS, FREQUENCY = 20e-6, 1.0  # [m], [Hz] the circle
REFERENCE_RATE = 200.0  # [Hz] the controller advances the latest reference to each sample
XY = ("-p", "joints:=['x', 'y']")  # quoted: YAML reads a bare y as true


def test_an_xy_loop_tracks_a_circle_and_commands_both_joints_together(
        ros_env, ros_client, tmp_path) -> None:
    from std_msgs.msg import Float64MultiArray
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from piezo_control.ros.processes import start_node

    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    nodes = {"plant": [*params, "-p", "preset:=px300_xy", *XY],
             "controller": [*params, *XY, "-p", "learning:=none",
                            "-p", "coupling:=[1.0, 0.00987, 0.02007, 1.0]"]}
    processes = [start_node(name, args, ros_env, tmp_path / f"{name}.log")
                 for name, args in nodes.items()]
    log = TopicLog(ros_client, "displacement")
    commands: list[tuple[float, ...]] = []
    command_log = ros_client.node.create_subscription(
        Float64MultiArray, "voltage_commands", lambda m: commands.append(tuple(m.data)), 1000)
    publisher = ros_client.node.create_publisher(JointTrajectory, "reference", 10)
    start = ros_client.node.get_clock().now().nanoseconds

    def publish() -> None:
        now = ros_client.node.get_clock().now()
        w, t = 2.0 * math.pi * FREQUENCY, (now.nanoseconds - start) * 1e-9
        message = JointTrajectory(joint_names=["x", "y"])
        message.header.stamp = now.to_msg()
        message.points = [JointTrajectoryPoint(
            positions=[RADIUS * math.cos(w * t), RADIUS * math.sin(w * t)],
            velocities=[-RADIUS * w * math.sin(w * t), RADIUS * w * math.cos(w * t)],
            accelerations=[-RADIUS * w * w * math.cos(w * t), -RADIUS * w * w * math.sin(w * t)])]
        publisher.publish(message)

    timer = ros_client.node.create_timer(1.0 / REFERENCE_RATE, publish)
    try:
        assert ros_client.spin_until(lambda: len(log.rows) > 500, STARTUP_TIMEOUT), "\n".join(
            p.read_text() for p in tmp_path.glob("*.log"))
        ros_client.spin_for(2.0)  # the start ramp and the adaptation
        log.take()
        ros_client.spin_for(3.0)
        stamps, positions = log.take()
        assert log.names == ["x", "y"] and all(len(c) == 2 for c in commands)
        x, y = positions["x"], positions["y"]
        miss = np.abs(np.hypot(x, y) - RADIUS)
        print(f"\n{stamps.size} samples, radius off by {1e6 * np.median(miss):.3f} um (median),"
              f" {1e6 * np.percentile(miss, 95):.3f} um (95 %), {len(commands)} commands")
        # A stall of the plant stops the stage on the circle, so the radius holds through it;
        # the bounds are loose, as test_ros_two_axes', for a loaded 2-core machine (medians of
        # 0.2-0.6 um measured under a load average of 17). What this test is about: both
        # joints follow their own reference, each on its own axis.
        assert stamps.size > 300
        assert np.median(miss) < 0.1 * RADIUS
        assert np.ptp(x) > 1.8 * RADIUS and np.ptp(y) > 1.8 * RADIUS
    finally:
        ros_client.node.destroy_timer(timer)
        ros_client.node.destroy_subscription(command_log)
        ros_client.node.destroy_subscription(log.subscription)
        ros_client.node.destroy_publisher(publisher)
        codes = stop_all(processes)
    assert codes == [0, 0]
