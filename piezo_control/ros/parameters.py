"""ROS parameters of the core's typed configurations: descriptors from their ParamSpec tables,
and set requests passed to the core, which validates and applies each set atomically.

A float parameter is DOUBLE, as ``ros2 param describe`` shows it; a number given for it another
way is taken as that float before rclpy checks the type: an integer (``ros2 param set
/controller ki 5``, ``-p ki:=5``), as the core takes it, or a string that is a number (``3e-05``,
which YAML 1.1 reads as a string, in ``ros2 param set`` and in ``ros2 param load`` of a dump).
"""


from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping, Sequence
from typing import Any, TypeVar

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    ParameterType,
    SetParametersResult,
)
from rcl_interfaces.msg import Parameter as ParameterMsg
from rclpy.node import Node
from rclpy.parameter import Parameter

from piezo_control.params.config import Config, table
from piezo_control.params.spec import ParamSpec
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
    values = check_launch_values(node, specs)
    for spec in specs.values():
        if spec.kind is float and (number := as_float(values.get(spec.name))) is not None:
            node.declare_parameter(spec.name, number, descriptor(spec), ignore_override=True)
        else:  # the launch value, if any, or the default
            node.declare_parameter(spec.name, spec.default, descriptor(spec))
    node.set_descriptor("use_sim_time", sim_time_descriptor())
    return config.of({name: node.get_parameter(name).value for name in specs})


def check_launch_values(node: Node, specs: Mapping[str, ParamSpec]) -> dict[str, Any]:
    """Check the launch values of ``specs`` before they are declared, where rclpy would refuse
    a bad one with a traceback.

    Parameters
    ----------
    node : Node
        The node, its parameters not declared yet.
    specs : mapping of str to ParamSpec
        The parameters to check, by name.

    Returns
    -------
    dict of str to value
        The node's launch values by name (:func:`~piezo_control.ros.rclpy_adapter.launch_values`).

    Raises
    ------
    ValueError
        One line naming the first bad launch value, its value and what the parameter takes.
    """
    values = launch_values(node)
    for name, spec in specs.items():
        if name in values:
            number = as_float(values[name]) if spec.kind is float else None
            try:
                spec.validate(values[name] if number is None else number)
            except ValueError as error:
                raise ValueError(f"bad launch value {name}:={values[name]!r}: {error}"
                                 f" (takes {spec.allowed()})") from None
    return values


def accept_parameter_sets(node: Node, config: type[Config],
                          configure: Callable[[dict[str, Any]], None]) -> None:
    """From now on each set request of ``config``'s parameters goes to ``configure``.

    ``configure`` (the runtime's: it validates in the core) takes all of its changes (an atomic
    set) or raises ValueError having changed nothing; the request is then refused with that
    reason and ROS keeps the values it had. Parameters ``config`` does not have (rclpy's) pass:
    rclpy has checked them already. Call it after :func:`declare_parameters`: rclpy also runs
    these callbacks for declarations. A number given another way for a float parameter
    becomes that float before rclpy checks its type (:func:`as_floats`).

    Parameters
    ----------
    node : Node
        The node, its parameters declared.
    config : type of Config
        The configuration they were declared from.
    configure : callable
        ``configure(changes)``, the changes by parameter name.
    """
    specs = table(config)
    owned = frozenset(specs)
    floats = frozenset(name for name, spec in specs.items() if spec.kind is float)
    node.add_pre_set_parameters_callback(lambda parameters: as_floats(parameters, floats))

    def on_set(parameters: Sequence[Parameter]) -> SetParametersResult:
        try:
            configure({p.name: p.value for p in parameters if p.name in owned})
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        return SetParametersResult(successful=True)

    node.add_on_set_parameters_callback(on_set)



# A number as YAML 1.2 and Python write it; YAML 1.1 (ros2 param set, rclpy's parameter file
# reading) takes one without a decimal point and a signed exponent, as 3e-05, for a string.
_NUMBER = re.compile(r"[-+]?(\.[0-9]+|[0-9]+(\.[0-9]*)?)([eE][-+]?[0-9]+)?")


def as_float(value: object) -> float | None:
    """A value given for a float parameter as that float, if it is a number another way.

    Parameters
    ----------
    value : object
        The value: an integer (``ki 5``), or a string that is a number (``3e-05``: rclpy's
        ``ros2 param load`` reads a dumped ``3.0e-05`` back as the string ``3e-05``).

    Returns
    -------
    float or None
        The float; None for a float or any other value (rclpy or the core refuses it).
    """
    if isinstance(value, int) and not isinstance(value, bool):
        return float(value)
    if isinstance(value, str) and _NUMBER.fullmatch(value.strip()):
        return float(value)
    return None


def as_floats(parameters: Sequence[Parameter], floats: frozenset[str]) -> list[Parameter]:
    """The parameters of a set request, a number given another way for a float parameter as
    that float (:func:`as_float`).

    Parameters
    ----------
    parameters : sequence of Parameter
        The request's parameters.
    floats : frozenset of str
        The names of the float (DOUBLE) parameters.

    Returns
    -------
    list of Parameter
        The same parameters, those converted replaced.
    """
    return [Parameter(p.name, Parameter.Type.DOUBLE, number)
            if p.name in floats and (number := as_float(p.value)) is not None else p
            for p in parameters]


def wrong_type_reason(node: Node, parameter: ParameterMsg) -> str | None:
    """The reason to give for a string set to a float parameter, which rclpy refuses as a wrong
    type: the parameter, the text, and how to write a float.

    Parameters
    ----------
    node : Node
        The node whose parameter it is.
    parameter : rcl_interfaces.msg.Parameter
        One parameter of a set request.

    Returns
    -------
    str or None
        The reason; None for any other parameter or value.
    """
    if (parameter.value.type != ParameterType.PARAMETER_STRING
            or not node.has_parameter(parameter.name)
            or node.describe_parameter(parameter.name).type != ParameterType.PARAMETER_DOUBLE):
        return None
    return (f"wrong type: {parameter.name} takes a float (DOUBLE), not the string"
            f" {parameter.value.string_value!r}: write a number, e.g. 3.0e-5 or 5.0")
