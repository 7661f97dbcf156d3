"""What piezo_control.ros.rclpy_adapter takes from rclpy beyond its public API, checked against the
installed rclpy: each failure names what rclpy changed and what in the package depends on it."""

from __future__ import annotations

import time
from collections.abc import Callable

import pytest
from rcl_interfaces.msg import Parameter as ParameterMsg
from rcl_interfaces.msg import ParameterType, ParameterValue
from rcl_interfaces.srv import GetParameters, SetParameters
from rclpy.node import Node
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from piezo_control.ros.rclpy_adapter import (
    HostedParameterServices,
    launch_values,
    log_line,
    refuse_unavailable_transitions,
    request_taker,
)

ISOLATED = {"use_global_arguments": False, "start_parameter_services": False}


def test_launch_values_are_what_a_declaration_takes(ros_client):
    node = Node("adapter_launch", cli_args=["--ros-args", "-p", "kp:=2.5", "-p", "mode:=pi"],
                parameter_overrides=[Parameter("seed", value=7)], **ISOLATED)
    try:
        values = launch_values(node)
        assert values == {"kp": 2.5, "mode": "pi", "seed": 7}, (
            "rclpy's Node._parameter_overrides no longer holds the -p and parameter_overrides"
            f" values by name (got {values}): parameters.check_launch_values reads them there")
        assert node.declare_parameter("kp", 1.0).value == 2.5, (
            "a declaration no longer takes the value launch_values reads: the launch values"
            " checked are not those the node gets")
    finally:
        node.destroy_node()


def test_launch_values_name_what_is_missing():
    with pytest.raises(RuntimeError, match=r"Node\._parameter_overrides"):
        launch_values(object())


def test_an_unavailable_transition_is_refused_not_raised(ros_client):
    from lifecycle_msgs.msg import Transition
    from lifecycle_msgs.srv import ChangeState
    from rclpy.lifecycle import LifecycleNode

    node = LifecycleNode("adapter_lifecycle", use_global_arguments=False)
    try:
        refuse_unavailable_transitions(node)
        change = node._service_change_state.callback
        activate = ChangeState.Request(transition=Transition(id=Transition.TRANSITION_ACTIVATE))
        assert not change(activate, ChangeState.Response()).success  # unconfigured: refused
        configure = ChangeState.Request(transition=Transition(label="configure"))
        assert change(configure, ChangeState.Response()).success
        assert change(activate, ChangeState.Response()).success
    finally:
        node.destroy_node()


def test_refusing_transitions_names_what_is_missing():
    with pytest.raises(RuntimeError, match=r"_service_change_state"):
        refuse_unavailable_transitions(object())


def test_a_request_is_taken_and_answered_without_an_executor(ros_client):
    host = Node("_adapter_host", **ISOLATED)
    service = host.create_service(Trigger, "/adapter_probe/trigger", lambda q, r: r)
    client = ros_client.node.create_client(Trigger, "/adapter_probe/trigger")
    try:
        take = request_taker(service)
        assert take() == (None, None), "an empty take no longer answers (None, None)"
        assert ros_client.spin_until(client.service_is_ready, 10.0)
        answered = None
        for _ in range(3):  # a reply sent before its path matched is lost: ask again
            future = client.call_async(Trigger.Request())
            request, header = _taken(take, ros_client.spin_once, 10.0)
            assert isinstance(request, Trigger.Request), (
                f"Service.handle.service_take_request gave {request!r}, not the request")
            service.send_response(Trigger.Response(success=True, message="taken"), header)
            if ros_client.spin_until(future.done, 2.0):
                answered = future.result()
                break
            client.remove_pending_request(future)
        assert answered is not None and answered.message == "taken", (
            "the header of a taken request no longer carries the answer back")
    finally:
        ros_client.node.destroy_client(client)
        host.destroy_node()


def _taken(take: Callable[[], tuple], spin: Callable[[float], None],
           timeout: float) -> tuple:
    deadline = time.monotonic() + timeout
    while (taken := take())[0] is None and time.monotonic() < deadline:
        spin(0.01)
    return taken


def test_hosted_parameter_services_carry_the_nodes_names_and_act_on_it(ros_client):
    node = Node("probe", namespace="/adapter", **ISOLATED)
    host = Node("_probe_host", namespace="/adapter", **ISOLATED, parameter_overrides=[
        Parameter("start_type_description_service", value=False)])
    try:
        hosted = HostedParameterServices(node, host)
        services = {service.srv_type: service for service in host.services}
        names = {service.service_name for service in services.values()}
        assert names == {f"/adapter/probe/{name}" for name in (
            "describe_parameters", "get_parameters", "get_parameter_types", "list_parameters",
            "set_parameters", "set_parameters_atomically")}, (
            f"rclpy's ParameterService no longer names its services from get_name(): {names}")
        on = ParameterMsg(name="use_sim_time", value=ParameterValue(
            type=ParameterType.PARAMETER_BOOL, bool_value=True))
        result = services[SetParameters].callback(SetParameters.Request(parameters=[on]),
                                                  SetParameters.Response()).results[0]
        assert result.successful and node.get_parameter("use_sim_time").value is True, (
            "rclpy's ParameterService no longer sets the parameters of the node it was given")
        got = services[GetParameters].callback(GetParameters.Request(names=["use_sim_time"]),
                                               GetParameters.Response())
        assert [value.bool_value for value in got.values] == [True]
        del hosted
    finally:
        host.destroy_node()
        node.destroy_node()


def test_cost_a_take_is_cheaper_than_an_executor_of_its_own(ros_client):
    """The adapter's reason to take requests itself: every look at the six services costs less
    than one empty spin_once(0) of an EventsExecutor spinning only them (minimum of many, so a
    loaded machine does not decide it). If this fails, the public way may do."""
    from rclpy.experimental import EventsExecutor

    from piezo_control.ros.parameter_requests import ParameterRequests

    node = Node("adapter_cost", **ISOLATED)
    requests = ParameterRequests(node)
    executor = EventsExecutor()
    try:
        takes = _fastest(lambda: requests.answer(sets_only=False, now=0.0))
        executor.add_node(requests.host)
        spins = _fastest(lambda: executor.spin_once(timeout_sec=0.0))
        print(f"\nsix takes {takes * 1e6:.1f} us, an empty EventsExecutor.spin_once(0)"
              f" {spins * 1e6:.1f} us (fastest of 300)")
        assert takes < spins, (
            f"six takes {takes * 1e6:.1f} us, an executor's empty spin {spins * 1e6:.1f} us:"
            " rclpy_adapter.request_taker may no longer be needed")
    finally:
        executor.shutdown()
        requests.destroy()
        node.destroy_node()


def _fastest(call: Callable[[], object], times: int = 300) -> float:
    best = float("inf")
    for _ in range(times):
        start = time.perf_counter()
        call()
        best = min(best, time.perf_counter() - start)
    return best


def test_a_log_line_is_written_as_the_logger_writes_it_and_filtered_by_its_level(ros_client,
                                                                                capfd):
    from rclpy.impl.logging_severity import LoggingSeverity
    from rclpy.logging import set_logger_level

    node = Node("adapter_log", **ISOLATED)
    try:
        logger = node.get_logger()
        log_line(logger, LoggingSeverity.INFO, "adapter line one")
        set_logger_level(logger.name, LoggingSeverity.WARN)
        log_line(logger, LoggingSeverity.INFO, "adapter line two")
        log_line(logger, LoggingSeverity.WARN, "adapter line three")
        text = "".join(capfd.readouterr())
        assert "[INFO]" in text and "[adapter_log]: adapter line one" in text, (
            "rclpy's rclpy_logging_rcutils_log no longer writes a node's line as the logger"
            f" does (got {text!r}): the nodes' log_event uses it")
        assert "adapter line two" not in text and "[WARN]" in text and "line three" in text, (
            "rclpy_logging_logger_is_enabled_for no longer follows the logger's level")
    finally:
        node.destroy_node()


def test_cost_a_log_line_is_cheaper_than_the_loggers_own(ros_client, capfd):
    """The adapter's reason to write lines itself: the logger's own info() looks for its caller
    in the source files (fastest of many, so a loaded machine does not decide it). If this
    fails, the logger may do."""
    from rclpy.impl.logging_severity import LoggingSeverity

    node = Node("adapter_log_cost", **ISOLATED)
    try:
        logger = node.get_logger()
        own = _fastest(lambda: logger.info("set kp: 1.0 -> 2.0"), 100)
        line = _fastest(lambda: log_line(logger, LoggingSeverity.INFO, "set kp: 1.0 -> 2.0"), 100)
        capfd.readouterr()
        print(f"\na line: logger.info {own * 1e6:.1f} us, log_line {line * 1e6:.1f} us"
              " (fastest of 100)")
        assert line < own, (f"log_line {line * 1e6:.1f} us, logger.info {own * 1e6:.1f} us:"
                            " rclpy_adapter.log_line may no longer be needed")
    finally:
        node.destroy_node()
