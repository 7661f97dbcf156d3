"""A controller (re)started into a running loop hears samples before anyone hears its commands:
until voltage_command has a subscriber the law must not run (it would wind up against a stage
its commands do not reach), and once one comes it starts from the safe 0 V without a jump.

Real processes: controller and reference generator on a ROS domain of their own; this process
plays the plant, publishing displacement, and subscribes to voltage_command only midway."""

from __future__ import annotations

import random
import time
from collections.abc import Callable
from pathlib import Path

import numpy as np
from ros_helpers import PI_LOOP, ROOT, STARTUP_TIMEOUT

HOLD = 50e-6  # [m] the constant reference; the "stage" stays at 0, so the error is 50 um
# [s] a sample's longest wait for the controller's row of it (under its displacement_timeout,
# 0.1 s: the watchdog never trips); then the next goes anyway
ANSWER_WAIT = 0.05


def test_law_waits_for_a_command_subscriber_then_starts_from_0V(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from trajectory_msgs.msg import JointTrajectory

    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import start_node, stop

    domain = random.randint(201, 232)  # not the session's: no other test's subscriptions
    env = dict(ros_env, ROS_DOMAIN_ID=str(domain))
    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    nodes = [start_node("reference_generator",
                        [*params, "-p", "waveform:=constant", "-p", f"offset:={HOLD}"], env,
                        tmp_path / "reference_generator.log"),
             start_node("controller", [*params, *PI_LOOP], env, tmp_path / "controller.log")]
    client = RosClient("piezo_link_test", domain_id=domain)
    try:
        states: list[tuple[float, ...]] = []  # reference, command, integrator, stamp [s]

        def keep(msg: JointState) -> None:
            values = dict(zip(msg.name, msg.position))
            states.append((values["reference"], values["command"], values["integrator"],
                           msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec))

        client.node.create_subscription(JointState, "/controller_state", keep, 1000)
        displacement = client.node.create_publisher(JointState, "/displacement", 1000)
        sample = JointState(name=["stage"], position=[0.0])
        k = 0

        def publish_for(seconds: float) -> None:
            """Samples 1 ms apart in stamps, at most one a ms, each followed by a wait for the
            controller's row of it (ANSWER_WAIT at most), spinning: the controller, whose input
            keeps only the newest, then skips none however loaded the machine, so its rows
            follow each other and the law's first ones are its start ramp's."""
            nonlocal k
            start, n = time.monotonic(), 0
            while time.monotonic() - start < seconds:
                k, n = k + 1, n + 1
                sample.header.stamp.sec, sample.header.stamp.nanosec = divmod(k * 1_000_000,
                                                                              10**9)
                displacement.publish(sample)
                client.spin_until(lambda: bool(states) and states[-1][3] > (k - 0.5) * 1e-3,
                                  ANSWER_WAIT)
                client.spin_for(start + n * 1e-3 - time.monotonic())

        log = tmp_path / "controller.log"

        def publish_until(done: Callable[[], bool]) -> None:
            """Samples until ``done()`` (asked every 0.1 s): what the test waits for is what
            the controller answered, never a count of messages in a wall-clock time."""
            deadline = time.monotonic() + STARTUP_TIMEOUT
            while not done():
                assert time.monotonic() < deadline, log.read_text()
                publish_for(0.1)

        # the controller's answers once the generator's 50 um is on the graph (this process
        # has it): the law, unheard, must integrate none of that error
        referenced: list[int] = []
        client.node.create_subscription(
            JointTrajectory, "/reference",
            lambda _: referenced or referenced.append(len(states)), 10)
        publish_until(lambda: "the law waits" in log.read_text() and bool(referenced)
                      and len(states) - referenced[0] >= 200)
        unheard = np.array(states)
        # nobody heard it: 0 V and nothing integrated, 50 um of error notwithstanding
        assert np.all(unheard[:, 1] == 0.0) and np.all(unheard[:, 2] == 0.0)

        commands: list[float] = []
        client.node.create_subscription(Float64, "/voltage_command",
                                        lambda m: commands.append(m.data), 1000)
        states.clear()

        def joined_for_a_while() -> bool:
            """The law runs, its commands arrive, and 200 answers followed its reference's
            joining the generator's."""
            running = [i for i, row in enumerate(states) if row[1] != 0.0]
            return bool(running and commands) and sum(
                row[0] == HOLD for row in states[running[0]:]) >= 200

        publish_until(joined_for_a_while)
        heard = np.array(states)
        first = np.flatnonzero(heard[:, 1] != 0.0)[0]
        # from the stage's 0 um onto the reference it had all along, over start_ramp (0.1 s;
        # test_core_controller_runtime times it): no 50 um step, however late the first
        # reference came. Per ms of stamps the law's reference rises at most 1.5 um (a quintic
        # over 0.1 s: 0.94 um; rows this process missed under load span several ms)
        joined = first + np.flatnonzero(heard[first:, 0] == HOLD)[0]
        assert heard[first, 0] < 0.1 * HOLD, heard[max(first - 30, 0):first + 3]
        ramp = heard[first - 1:joined + 1]
        assert np.all(np.diff(ramp[:, 0]) / np.maximum(np.diff(ramp[:, 3]), 1e-3) < 1.5e-3)
        # PI resumed from 0 V (its first command off 0 V a small step, then small steps behind
        # the ramp), not started afresh (kp e + ki e dt = 0.83 V at once at 50 um)
        assert abs(heard[first, 1]) < 0.5
        # then the law's own steps, per sample period (a row this process or the controller
        # missed spans several: the integrator integrates over the stamps' interval)
        periods = np.maximum(1.0, np.round(np.diff(heard[first - 1:, 3]) / 1e-3))
        assert np.max(np.abs(np.diff(heard[first - 1:, 1])) / periods) < 0.5
    finally:
        client.close()
        for node in nodes:
            stop(node)
