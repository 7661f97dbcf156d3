"""ROS parameters of the core's typed configurations: descriptors from their ParamSpec tables,
and set requests passed to the core, which validates and applies each set atomically."""


from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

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
from piezo_control.ros.rclpy_adapter import launch_values

_INT64_MAX = 2**63 - 1

C = TypeVar("C", bound=Config)


def sim_time_descriptor() -> ParameterDescriptor:
    """The descriptor of rclpy's own ``use_sim_time`` on the package's nodes: read-only, saying
    why (it can be set at run time, but the nodes choose their loop, deadlines or /clock, and
    their watchdogs' clock once, at start). A new one each call: rclpy keeps and amends it.

    Returns
    -------
    ParameterDescriptor
        A boolean, read-only, with its reason.
    """
    return ParameterDescriptor(
        description="use the /clock topic as the node's time; read-only: the node chooses its"
        " loop and its watchdogs' clock at start (set it at launch)", read_only=True,
        type=ParameterType.PARAMETER_BOOL)


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """The ROS descriptor of a ParamSpec.

    Parameters
    ----------
    spec : ParamSpec
        The parameter.

    Returns
    -------
    ParameterDescriptor
        Its description with unit and range, its numeric range, whether it is read-only.
    """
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
    """Declare the parameters of a Config on ``node``; launch values (``-p``,
    ``--params-file``) may set read-only ones.

    Parameters
    ----------
    node : Node
        The node.
    config : type of Config
        Its configuration.

    Returns
    -------
    Config
        The launch configuration.

    Raises
    ------
    ValueError
        A bad launch value, or combination of them: one line naming it.
    """
    specs = table(config)
    check_launch_values(node, specs)
    for spec in specs.values():
        node.declare_parameter(spec.name, spec.default, descriptor(spec))
    node.set_descriptor("use_sim_time", sim_time_descriptor())
    return config.of({name: node.get_parameter(name).value for name in specs})


def check_launch_values(node: Node, specs: Mapping[str, ParamSpec]) -> None:
    """Check the launch values of ``specs`` before they are declared, where rclpy would refuse
    a bad one with a traceback.

    Parameters
    ----------
    node : Node
        The node, its parameters not declared yet.
    specs : mapping of str to ParamSpec
        The parameters to check, by name.

    Raises
    ------
    ValueError
        One line naming the first bad launch value, its value and what the parameter takes.
    """
    values = launch_values(node)
    for name, spec in specs.items():
        if name in values:
            try:
                spec.validate(values[name])
            except ValueError as error:
                raise ValueError(f"bad launch value {name}:={values[name]!r}: {error}"
                                 f" (takes {spec.allowed()})") from None


def accept_parameter_sets(node: Node, config: type[Config],
                          configure: Callable[[dict[str, Any]], None]) -> None:
    """From now on each set request of ``config``'s parameters goes to ``configure``.

    ``configure`` (the runtime's: it validates in the core) takes all of its changes (an atomic
    set) or raises ValueError having changed nothing; the request is then refused with that
    reason and ROS keeps the values it had. Parameters ``config`` does not have (rclpy's) pass:
    rclpy has checked them already. Call it after :func:`declare_parameters`: rclpy also runs
    these callbacks for declarations.

    Parameters
    ----------
    node : Node
        The node, its parameters declared.
    config : type of Config
        The configuration they were declared from.
    configure : callable
        ``configure(changes)``, the changes by parameter name.
    """
    owned = frozenset(table(config))

    def on_set(parameters: Sequence[Parameter]) -> SetParametersResult:
        try:
            configure({p.name: p.value for p in parameters if p.name in owned})
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)
