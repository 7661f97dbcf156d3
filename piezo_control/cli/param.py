"""`piezo param list|get|set|describe NODE ...`: `ros2 param` without a ROS install.

Talks to a node's standard rcl_interfaces parameter services and prints as `ros2 param` does.
NODE may carry a namespace: /axis_x/controller. Exit code 1 when the node refuses or is absent.
"""

from __future__ import annotations

import argparse
import sys
from typing import TYPE_CHECKING, Any

from piezo_control.cli.verb import parse

if TYPE_CHECKING:
    from rcl_interfaces.msg import ParameterValue

    from piezo_control.ros.client import RosClient

DESCRIPTION = "list, get, set and describe a node's parameters, as `ros2 param`"
# rcl_interfaces' ParameterType numbers (0 not set, 1 bool, ... 9 string array) by name.
TYPE_NAMES = ("not set", "boolean", "integer", "double", "string", "byte array",
              "boolean array", "integer array", "double array", "string array")


def parse_value(text: str) -> Any:
    """VALUE as `ros2 param set` reads it (YAML: 1.5 double, 3 integer, true bool, else string).

    One deliberate difference: PyYAML (YAML 1.1) reads 4.17e6 as a string; here any text that
    Python reads as a float is a double, as YAML 1.2 says, since SI gains are written that way.
    """
    import yaml

    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError:
        return text
    if isinstance(value, str):
        try:
            return float(value)
        except ValueError:
            return value
    if value is None or not isinstance(value, bool | int | float | str):
        return text
    return value


def node_name(name: str) -> str:
    return name if name.startswith("/") else f"/{name}"


def type_name(number: int) -> str:
    return TYPE_NAMES[number] if 0 <= number < len(TYPE_NAMES) else str(number)


def value_text(value: ParameterValue) -> str:
    from piezo_control.ros.client import from_parameter_value

    if type_name(value.type) == "not set":
        return "Parameter not set."
    return f"{type_name(value.type).capitalize()} value is: {from_parameter_value(value)}"


def cmd_list(client: RosClient, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import ListParameters

    response = client.call(ListParameters, f"{args.node}/list_parameters",
                           ListParameters.Request())
    for name in sorted(response.result.names):
        print(f"  {name}")
    return 0


def cmd_get(client: RosClient, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import GetParameters

    response = client.call(GetParameters, f"{args.node}/get_parameters",
                           GetParameters.Request(names=[args.name]))
    if not response.values:
        print("Parameter not set.")
        return 1
    print(value_text(response.values[0]))
    return 0


def declared_value(value: Any, text: str, declared: int) -> Any:
    """``value`` (parse_value's of ``text``) in the parameter's declared type, where YAML's
    reading is only a spelling: 300 for a double is 300.0, a bare off or 3 for a string the
    text itself. rclpy would refuse either as the wrong type, naming no value."""
    if type_name(declared) == "double" and type(value) is int:
        return float(value)
    if type_name(declared) == "string" and not isinstance(value, str):
        return text
    return value


def cmd_set(client: RosClient, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import DescribeParameters

    value = parse_value(args.value)
    described = client.call(DescribeParameters, f"{args.node}/describe_parameters",
                            DescribeParameters.Request(names=[args.name]))
    if not described.descriptors:  # rclpy's own reason names no parameter ("[]")
        print(f"Setting parameter failed: {args.node} has no parameter {args.name}"
              f" (`piezo param list {args.node}` lists them)", file=sys.stderr)
        return 1
    value = declared_value(value, args.value, described.descriptors[0].type)
    [(successful, reason)] = client.set_parameters(args.node, {args.name: value})
    suffix = f": {reason}" if reason else ""
    if successful:
        print(f"Set parameter successful{suffix}")
        return 0
    print(f"Setting parameter failed{suffix}", file=sys.stderr)
    return 1


def cmd_describe(client: RosClient, args: argparse.Namespace) -> int:
    from rcl_interfaces.srv import DescribeParameters

    response = client.call(DescribeParameters, f"{args.node}/describe_parameters",
                           DescribeParameters.Request(names=[args.name]))
    if not response.descriptors:
        print(f"Parameter {args.name} not found", file=sys.stderr)
        return 1
    d = response.descriptors[0]
    print(f"Parameter name: {d.name}")
    print(f"  Type: {type_name(d.type)}")
    if d.description:
        print(f"  Description: {d.description}")
    print("  Constraints:")
    if d.read_only:
        print("    Read only: true")
    for span in (*d.floating_point_range, *d.integer_range):
        print(f"    Min value: {span.from_value}")
        print(f"    Max value: {span.to_value}")
        if span.step:
            print(f"    Step: {span.step}")
    if d.additional_constraints:
        print(f"    Additional constraints: {d.additional_constraints}")
    return 0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    verbs = parser.add_subparsers(dest="verb", required=True)
    for verb, function, extra in (("list", cmd_list, ()), ("get", cmd_get, ("name",)),
                                  ("set", cmd_set, ("name", "value")),
                                  ("describe", cmd_describe, ("name",))):
        sub = verbs.add_parser(verb)
        sub.add_argument("node", type=node_name, help="node name, e.g. /controller or /x/plant")
        for argument in extra:
            sub.add_argument(argument)
        sub.set_defaults(function=function)


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    import rclpy

    from piezo_control.ros.client import RosClient

    client = RosClient("piezo_param")
    try:
        return args.function(client, args)
    except TimeoutError as error:
        print(f"error: {error}", file=sys.stderr)
        return 1
    finally:
        client.close()
        rclpy.try_shutdown()
