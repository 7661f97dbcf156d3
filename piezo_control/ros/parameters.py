"""ROS parameters from the core's ParamSpec tables: descriptors, and atomic validated sets."""


from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.node import Node
from rclpy.parameter import Parameter

from piezo_control.core.parameters import ParamSpec, Value, validated

_INT64_MAX = 2**63 - 1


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


class ParameterBinding:
    """Declares a ParamSpec table on a node and applies changes atomically, or refuses them.

    ``apply(changes)`` receives the validated changes of one set request (all of an atomic set)
    and must either take all of them or raise ValueError having changed nothing; the request is
    then refused with that reason and the stored parameters stay as they were.
    """

    def __init__(
        self, node: Node, table: Mapping[str, ParamSpec],
        apply: Callable[[dict[str, Value]], None],
    ) -> None:
        self._table = table
        self._apply = apply
        for spec in table.values():
            node.declare_parameter(spec.name, spec.default, descriptor(spec))
        # Launch-time values (-p, --params-file) may set read-only parameters; still validated.
        self.values: dict[str, Value] = validated(
            table, {name: node.get_parameter(name).value for name in table}, allow_read_only=True
        )
        # Registered after declaring: rclpy also runs these callbacks for declarations.
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        try:
            changes = validated(self._table, {p.name: p.value for p in parameters})
            self._apply(changes)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.values.update(changes)
        return SetParametersResult(successful=True)
