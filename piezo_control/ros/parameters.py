"""ROS parameters of the core's typed configurations: descriptors from their ParamSpec tables,
and set requests passed to the core, which validates and applies each set atomically."""


from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar
from weakref import WeakKeyDictionary

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from piezo_control.params.spec import Config, ParamSpec, table

_INT64_MAX = 2**63 - 1

# rclpy's own use_sim_time can be set at run time, but the nodes choose their loop (deadlines or
# /clock) and their watchdogs' clock once, at start: it is read-only, saying why.
SIM_TIME_DESCRIPTOR = ParameterDescriptor(
    description="use the /clock topic as the node's time; read-only: the node chooses its loop"
    " and its watchdogs' clock at start (set it at launch)", read_only=True,
    type=ParameterType.PARAMETER_BOOL)

C = TypeVar("C", bound=Config)

_OWNED: WeakKeyDictionary[Node, set[str]] = WeakKeyDictionary()  # the names each node's Config has


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ROS descriptor of a ParamSpec: description with unit and range, numeric range, read-only."""
    desc = ParameterDescriptor(
        name=spec.name, description=spec.describe(), read_only=spec.read_only
    )
    if spec.low is None and spec.high is None:
        return desc
    if spec.kind is float:
        desc.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if spec.low is None else float(spec.low),
            to_value=math.inf if spec.high is None else float(spec.high),
        )]
    elif spec.kind is int:
        desc.integer_range = [IntegerRange(
            from_value=-_INT64_MAX if spec.low is None else int(spec.low),
            to_value=_INT64_MAX if spec.high is None else int(spec.high),
        )]
    return desc


def declare_parameters(node: Node, config: type[C]) -> C:
    """Declare the parameters of a Config on ``node`` and return the launch configuration
    (launch values, -p or --params-file, may set read-only parameters); ValueError naming a
    bad one."""
    specs = table(config)
    check_launch_values(node, specs)
    for spec in specs.values():
        node.declare_parameter(spec.name, spec.default, descriptor(spec))
    node.set_descriptor("use_sim_time", SIM_TIME_DESCRIPTOR)
    _OWNED[node] = set(specs)
    return config.of({name: node.get_parameter(name).value for name in specs})


def check_launch_values(node: Node, specs: Mapping[str, ParamSpec]) -> None:
    """ValueError of one line naming the first bad launch value, its value and what the
    parameter takes; checked before declaring, where rclpy would refuse it with a traceback."""
    # rclpy keeps the -p and --params-file values of the node here until each is declared
    overrides: Mapping[str, Parameter] = node._parameter_overrides
    for name, spec in specs.items():
        if name in overrides:
            value = overrides[name].value
            try:
                spec.validate(value)
            except ValueError as error:
                raise ValueError(f"bad launch value {name}:={value!r}: {error}"
                                 f" (takes {spec.allowed()})") from None


def accept_parameter_sets(node: Node, configure: Callable[[dict[str, Any]], None]) -> None:
    """From now on each set request goes to ``configure`` (the runtime's: it validates in the
    core), which takes all of its changes (an atomic set) or raises ValueError having changed
    nothing; the request is then refused with that reason and ROS keeps the values it had.
    Parameters the Config does not own (rclpy's) pass: rclpy has checked them already."""
    owned = _OWNED[node]

    def on_set(parameters: Sequence[Parameter]) -> SetParametersResult:
        try:
            configure({p.name: p.value for p in parameters if p.name in owned})
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    # After declaring: rclpy also runs these callbacks for declarations.
    node.add_on_set_parameters_callback(on_set)
