"""Parameters as a user meets them with the ros2 CLI: launch values refused in one line, rclpy's
own parameters (use_sim_time) refused with their true reason, a node's own dump loadable."""

from __future__ import annotations

import subprocess
from collections.abc import Iterator

import numpy as np
import pytest

from piezo_control.ros.processes import node_command

BAD_LAUNCH_VALUES = [
    ("controller", "kp:=-5.0", "[0, 1e+12] V/m"),
    ("controller", "voltage_max:=.nan", "[-10000, 10000] V"),
    ("controller", "kp:=abc", "a float"),
    ("controller", "mode:=bogus", "one of pi, adaptive"),
    ("controller", "feedforward:=off", "bare on/off/yes/no as a bool: quote it"),
    ("plant", "rate:=0.5", "[1, 100000] Hz"),
]


@pytest.fixture(scope="module")
def refused(ros_env) -> dict[tuple[str, str], tuple[int, str]]:
    """(executable, value) -> (exit code, stderr) of each node of BAD_LAUNCH_VALUES, all started
    at once (each exits at its parameters: the six share the two cores, not six start-ups in
    a row), for the module's tests to read."""
    started = {(executable, value): subprocess.Popen(
        node_command(executable, ["-p", value]), stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE, text=True, stdin=subprocess.DEVNULL)
        for executable, value, _ in BAD_LAUNCH_VALUES}
    results = {}
    for key, process in started.items():
        _, stderr = process.communicate(timeout=120)
        results[key] = (process.returncode, stderr)
    return results


@pytest.mark.parametrize(("executable", "value", "takes"), BAD_LAUNCH_VALUES)
def test_a_bad_launch_value_is_one_line_and_exit_2(refused, executable, value, takes):
    returncode, stderr = refused[executable, value]
    assert returncode == 2, stderr
    lines = stderr.splitlines()
    assert len(lines) == 1, stderr
    name = value.split(":=")[0]
    assert lines[0].startswith(f"error: bad launch value {name}:=")
    assert takes in lines[0]


@pytest.fixture
def controller(ros_env: dict[str, str]) -> Iterator[object]:
    """A controller node in this process (set requests go through rclpy's own checks and the
    node's callback, as a `ros2 param set` does)."""
    import rclpy

    from piezo_control.ros.nodes.controller import ControllerNode

    owner = not rclpy.ok()  # the session's client may have initialised rclpy already
    if owner:
        rclpy.init()
    node = ControllerNode()
    yield node
    node.destroy_node()
    if owner:
        rclpy.try_shutdown()


def test_use_sim_time_is_read_only_saying_why(controller):
    described = controller.describe_parameter("use_sim_time")
    assert described.read_only
    assert "chooses its loop" in described.description
    result = controller.set_parameters([_param("use_sim_time", True)])[0]
    assert not result.successful
    assert "read-only" in result.reason and "unknown" not in result.reason
    assert controller.get_parameter("use_sim_time").value is False


def test_own_dump_loads_but_for_the_read_only_ones(controller):
    """Every parameter set one by one to its own value (`ros2 param load` of a `param dump`):
    all succeed except the read-only ones, refused as read-only; kp changed along the way."""
    names = [name for name in controller.list_parameters([], 0).names
             if not name.startswith("qos_overrides")]
    values = {name: controller.get_parameter(name).value for name in names}
    values["kp"] = 123.0
    for name, value in values.items():
        result = controller.set_parameters([_param(name, value)])[0]
        if controller.describe_parameter(name).read_only:
            assert not result.successful and "read-only" in result.reason, name
        else:
            assert result.successful, (name, result.reason)
    assert controller.runtime.config.laws.pi.kp == 123.0


def test_a_set_request_waits_for_the_loop_between_samples(controller):
    """No executor spins the parameter services: a set request from another node is answered
    only when a loop says it is between samples, and is then applied in the node."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParametersAtomically
    from rclpy.executors import SingleThreadedExecutor

    from piezo_control.ros.client import RosClient, to_parameter_value
    from piezo_control.ros.parameter_requests import ServingExecutor

    client = RosClient("test_parameter_requests")
    serving = ServingExecutor(SingleThreadedExecutor())  # never spun: its loop serves
    serving.add_node(controller)
    try:
        service = client.node.create_client(SetParametersAtomically,
                                            "/controller/set_parameters_atomically")
        assert client.spin_until(service.service_is_ready, 10.0)
        future = service.call_async(SetParametersAtomically.Request(
            parameters=[Parameter(name="kp", value=to_parameter_value(321.0))]))
        client.spin_for(0.3)
        assert not future.done()
        assert controller.runtime.config.laws.pi.kp != 321.0
        for _ in range(500):
            serving.between_samples()
            if client.spin_until(future.done, 0.01):
                break
        assert future.result().result.successful
        assert controller.runtime.config.laws.pi.kp == 321.0
        assert controller.get_parameter("kp").value == 321.0
    finally:
        client.close()
        serving.shutdown()


def _param(name: str, value: object) -> object:
    from rclpy.parameter import Parameter

    return Parameter(name, value=value)


def test_nodes_of_another_joint_track(ros_env, ros_client, topic_log, tmp_path):
    """joint:=x on all three nodes (the demo's parameters): displacement names x and the loop
    tracks as with the default joint."""
    from ros_helpers import start_axis, stop_all, wait_for_loop

    displacement, state = topic_log("/j/displacement"), topic_log("/j/controller_state")
    joint = ["-p", "joint:=x"]
    processes = start_axis("/j", ros_env, tmp_path, {name: joint for name in (
        "plant", "reference_generator", "controller")})
    try:
        wait_for_loop(ros_client, state, processes, tmp_path)
        # The plant is another participant than the controller: hearing controller_state does
        # not mean this process has matched displacement yet (a missed first announcement
        # waits for the next, seconds later, on a loaded machine).
        ros_client.spin_until(lambda: bool(displacement.names), 10.0)
        state.take()
        ros_client.spin_for(2.0)
        _, values = state.take()
    finally:
        assert stop_all(processes) == [0, 0, 0]
    assert displacement.names == ["x"]
    assert values["error"].size > 1000
    assert np.sqrt(np.mean(values["error"][500:] ** 2)) < 7.5e-6  # as test_ros_loop's bound


def test_a_controller_of_another_joint_says_so_once_and_holds(ros_env, ros_client, tmp_path):
    """A controller of joint x fed joint stage: the mismatch once in its log, with both
    names, and 0 V held throughout."""
    from std_msgs.msg import Float64

    from piezo_control.ros.processes import running

    commands: list[float] = []
    subscription = ros_client.node.create_subscription(
        Float64, "/m/voltage_command", lambda msg: commands.append(msg.data), 100)
    namespace = ["-r", "__ns:=/m"]
    try:
        with running([("plant", namespace), ("controller", [*namespace, "-p", "joint:=x"])],
                     ros_env, tmp_path):
            ros_client.spin_until(lambda: len(commands) > 300, 60.0)
            ros_client.spin_for(1.0)
    finally:
        ros_client.node.destroy_subscription(subscription)
    log = (tmp_path / "1_controller.log").read_text()
    said = "wrong_joint (it names stage, the controller's joint is x)"
    assert log.count(said) == 1, log
    assert len(commands) > 300 and set(commands) == {0.0}
