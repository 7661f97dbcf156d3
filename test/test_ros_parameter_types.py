"""Numbers as the ros2 CLI writes them: an integer for a float parameter taken as the float, so is
a number YAML 1.1 reads as a string (3e-05), any other string refused saying how to write a
float, `ros2 param dump` loaded back unchanged, and `ros2 param describe` still DOUBLE."""

from __future__ import annotations

from collections.abc import Callable, Iterator
from pathlib import Path

import pytest
import yaml

from piezo_control.params.tables import NODE_PARAMS
from piezo_control.ros.parameters import as_float


@pytest.fixture
def served(ros_env: dict[str, str]) -> Iterator[Callable[[str], tuple]]:
    """``served(name)``: a node of this package in this process, its parameter services served
    between samples as its loop serves them, and a client; (node, client, call(future))."""
    import rclpy
    from rclpy.executors import SingleThreadedExecutor

    from piezo_control.ros.client import RosClient
    from piezo_control.ros.nodes.controller import ControllerNode
    from piezo_control.ros.nodes.excitation import ExcitationNode
    from piezo_control.ros.nodes.plant import PlantNode
    from piezo_control.ros.nodes.reference_generator import ReferenceGeneratorNode
    from piezo_control.ros.parameter_requests import ServingExecutor

    owner = not rclpy.ok()
    if owner:
        rclpy.init()
    client = RosClient("test_parameter_types")
    serving = ServingExecutor(SingleThreadedExecutor())  # never spun: as a loop serves
    nodes = []

    def make(name: str) -> tuple:
        node = {"controller": ControllerNode, "excitation": ExcitationNode, "plant": PlantNode,
                "reference_generator": ReferenceGeneratorNode}[name]()
        nodes.append(node)
        serving.add_node(node)

        def call(future: object) -> object:
            for _ in range(1000):
                serving.between_samples()
                if client.spin_until(future.done, 0.01):
                    return future.result()
            raise AssertionError("no answer")

        return node, client, call

    yield make
    for node in nodes:
        serving.stop_serving(node)
        node.destroy_node()
    client.close()
    serving.shutdown()
    if owner:
        rclpy.try_shutdown()


def _set(client: object, call: Callable, node: str, texts: dict[str, str]) -> list:
    """`ros2 param set NODE NAME TEXT` of each: the text read as ros2param reads it."""
    from rcl_interfaces.msg import Parameter
    from rcl_interfaces.srv import SetParameters
    from rclpy.parameter import get_parameter_value

    service = client.node.create_client(SetParameters, f"/{node}/set_parameters")
    assert client.spin_until(service.service_is_ready, 10.0)
    request = SetParameters.Request(parameters=[
        Parameter(name=name, value=get_parameter_value(text)) for name, text in texts.items()])
    return call(service.call_async(request)).results


def test_an_integer_for_a_float_is_that_float_and_describe_says_double(served):
    from rcl_interfaces.msg import ParameterType

    controller, client, call = served("controller")
    results = _set(client, call, "controller", {"ki": "5", "learning_bound": "3.0e-5"})
    assert all(r.successful for r in results), [r.reason for r in results]
    assert controller.get_parameter("ki").value == 5.0
    assert isinstance(controller.get_parameter("ki").value, float)
    assert controller.runtime.config.laws.pi.ki == 5.0
    assert controller.get_parameter("learning_bound").value == 3e-5
    described = controller.describe_parameter("ki")
    assert described.type == ParameterType.PARAMETER_DOUBLE and not described.dynamic_typing


def test_a_number_yaml_reads_as_a_string_is_the_float(served):
    controller, client, call = served("controller")
    result, = _set(client, call, "controller", {"learning_bound": "3e-05"})
    assert result.successful, result.reason
    assert controller.get_parameter("learning_bound").value == 3e-5
    assert controller.runtime.config.learning.learning_bound == 3e-5


def test_another_string_for_a_float_says_how_to_write_one(served):
    controller, client, call = served("controller")
    before = controller.get_parameter("ki").value
    result, = _set(client, call, "controller", {"ki": "fast"})
    assert not result.successful
    assert result.reason == ("wrong type: ki takes a float (DOUBLE), not the string 'fast':"
                             " write a number, e.g. 3.0e-5 or 5.0")
    assert controller.get_parameter("ki").value == before


@pytest.mark.parametrize(("value", "number"), [
    (5, 5.0), ("3e-05", 3e-5), ("-1E3", -1000.0), (" 2.5 ", 2.5), (".5e+1", 5.0),
    (True, None), ("fast", None), ("inf", None), ("nan", None), ("1e", None), (2.0, None)])
def test_as_float(value, number):
    assert as_float(value) == number
    assert number is None or type(as_float(value)) is float


# The recorder's output, set to the bag it writes, is refused as not empty: its own matter.
@pytest.mark.parametrize("node_name", ["controller", "excitation", "plant",
                                       "reference_generator"])
def test_dump_then_load_round_trips_every_writable_parameter(served, tmp_path: Path,
                                                             node_name: str):
    """`ros2 param dump` (yaml.dump of the values) then `ros2 param load` (rclpy's
    parameter_dict_from_yaml_file through the parameter client): every writable parameter
    accepted, every value unchanged, the read-only ones refused as read-only."""
    from rclpy.parameter_client import AsyncParameterClient

    node, client, call = served(node_name)
    names = list(NODE_PARAMS[node_name])
    values = {name: node.get_parameter(name).value for name in names}
    dump = tmp_path / "dump.yaml"
    dump.write_text(yaml.dump({f"/{node_name}": {"ros__parameters": values}},
                              default_flow_style=False))
    parameters = AsyncParameterClient(client.node, f"/{node_name}")
    assert parameters.wait_for_services(10.0)
    results = call(parameters.load_parameter_file(str(dump))).results
    assert len(results) == len(names)
    by_name = dict(zip(sorted(names), results))  # the file's order: yaml.dump sorts
    for name, result in by_name.items():
        if NODE_PARAMS[node_name][name].read_only:
            assert not result.successful and "read-only" in result.reason, name
        else:
            assert result.successful, (name, result.reason)
    after = {name: node.get_parameter(name).value for name in names}
    assert after == values
    assert {n: type(v) for n, v in after.items()} == {n: type(v) for n, v in values.items()}


def test_launch_values_an_integer_or_a_number_string_for_a_float(ros_env):
    """`-p ki:=5 -p learning_bound:=3e-05`: the node starts with the floats, DOUBLE."""
    import rclpy
    from rclpy.node import Node
    from rclpy.parameter import Parameter

    from piezo_control.control.config import ControllerConfig
    from piezo_control.ros.parameters import declare_parameters

    owner = not rclpy.ok()
    if owner:
        rclpy.init()
    node = Node("test_launch_floats", start_parameter_services=False, parameter_overrides=[
        Parameter("ki", value=5), Parameter("learning_bound", value="3e-05")])
    try:
        config = declare_parameters(node, ControllerConfig)
        assert config.laws.pi.ki == 5.0 and config.learning.learning_bound == 3e-5
        assert node.get_parameter("ki").type_ is Parameter.Type.DOUBLE
        assert node.get_parameter("learning_bound").value == 3e-5
    finally:
        node.destroy_node()
        if owner:
            rclpy.try_shutdown()
