"""Parameters: the spec of every tunable number, and the typed configurations built from them.

A configuration (:class:`Config`) is a frozen dataclass whose fields are parameters, each
declared with :func:`parameter` (default, unit, description, range: its :class:`ParamSpec`), or
sections, other configurations declared with :func:`section` (one control law's, say). Its
:func:`table` is the node's ParamSpec table: the nodes build their ROS parameter descriptors from
it and the core validates with it, so a value refused by ``ros2 param set`` is refused offline
with the same reason. A configuration is built once per accepted set of values; the code reads
its attributes, typed (a choice is an enum member), never a mapping of names.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from enum import Enum
from typing import Any, TypeVar

Value = float | int | str | bool

BIG = 1e12  # ranges wide enough for any plausible SI gain, finite so NaN/inf stay excluded

_SPEC, _ENUM, _SECTION = "spec", "enum", "section"  # what a field's metadata holds


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Value
    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    @property
    def kind(self) -> type:
        return type(self.default)

    def describe(self) -> str:
        """Description with unit and range, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f" [{self.unit}]"
        if self.choices:
            text += f"; one of {', '.join(self.choices)}"
        if self.low is not None or self.high is not None:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            text += f"; range [{low}, {high}]"
        return text

    def allowed(self) -> str:
        """What the parameter takes, for an error message: its type, choices or range, unit."""
        if self.choices:
            return f"one of {', '.join(self.choices)}"
        text = f"a {self.kind.__name__}"
        if self.low is not None or self.high is not None:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            text += f" in [{low}, {high}]"
        return f"{text} {self.unit}".rstrip()

    def validate(self, value: Any) -> Value:
        """The value as stored, or ValueError saying why it is refused."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is int and isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            # YAML (ros2 param set, -p NAME:=VALUE) reads a bare on, off, yes or no as a bool
            quote = " (YAML reads a bare on/off/yes/no as a bool: quote it)" if (
                kind is str and isinstance(value, bool)) else ""
            raise ValueError(f"{self.name} must be a {kind.__name__}, got"
                             f" {type(value).__name__}{quote}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{self.name} must be one of {', '.join(self.choices)}, got {value!r}")
        if kind in (float, int):
            if not math.isfinite(value):
                raise ValueError(f"{self.name} must be finite, got {value}")
            if self.low is not None and value < self.low:
                raise ValueError(f"{self.name} must be >= {self.low:g} {self.unit}, got {value:g}")
            if self.high is not None and value > self.high:
                raise ValueError(f"{self.name} must be <= {self.high:g} {self.unit}, got {value:g}")
        return value


def validated(
    table: Mapping[str, ParamSpec], changes: Mapping[str, Any], allow_read_only: bool = False
) -> dict[str, Value]:
    """Validate a whole set of changes; one bad value refuses them all (atomic set)."""
    clean: dict[str, Value] = {}
    for name, value in changes.items():
        spec = table.get(name)
        if spec is None:
            raise ValueError(f"unknown parameter {name!r}")
        if spec.read_only and not allow_read_only:
            raise ValueError(f"{name} is read-only: it is fixed when the node starts")
        clean[name] = spec.validate(value)
    return clean


def defaults(table: Mapping[str, ParamSpec]) -> dict[str, Value]:
    return {name: spec.default for name, spec in table.items()}


def parameter(default: Any, unit: str, description: str, low: float | None = None,
              high: float | None = None, *, choices: tuple[str, ...] | None = None,
              read_only: bool = False) -> Any:
    """A field of a Config that is a parameter of the same name. An Enum default makes the field
    that enum, its members' values the choices; a list default is copied for each Config."""
    metadata: dict[str, Any] = {}
    if isinstance(default, Enum):
        metadata[_ENUM] = type(default)
        choices, plain = tuple(member.value for member in type(default)), default.value
    else:
        plain = default
    metadata[_SPEC] = ParamSpec("", plain, unit, description, low, high, choices, read_only)
    if isinstance(default, list):
        return field(default_factory=lambda: list(default), metadata=metadata)
    return field(default=default, metadata=metadata)


def section(config: type[Config]) -> Any:
    """A field of a Config that is another Config (its parameters join the table in place)."""
    return field(default_factory=config, metadata={_SECTION: config})


C = TypeVar("C", bound="Config")


class Config:
    """Base of the typed configurations (see the module docstring). Subclasses are frozen
    dataclasses; their ``__post_init__`` checks what one parameter's range cannot (a pair of
    limits, a combination) and raises ValueError, so no invalid configuration exists."""

    @classmethod
    def of(cls: type[C], values: Mapping[str, Any] | None = None) -> C:
        """The configuration of ``values`` over the defaults, validated; read-only parameters
        may be given (as at launch)."""
        specs = table(cls)
        return _build(cls, {**defaults(specs), **validated(specs, values or {}, True)})

    def with_changes(self: C, changes: Mapping[str, Any]) -> C:
        """This configuration after one set request: validated, read-only parameters refused,
        the other values kept. ValueError (naming the parameter) refuses the whole set."""
        return _replaced(self, validated(table(type(self)), changes))

    def values(self) -> dict[str, Value]:
        """Every parameter by name, as ROS holds it (a choice as its string)."""
        out: dict[str, Value] = {}
        for item in _parameter_fields(type(self)):
            value = getattr(self, item.name)
            if _SECTION in item.metadata:
                out.update(value.values())
            else:
                out[item.name] = value.value if isinstance(value, Enum) else value
        return out


@functools.cache  # a parameter set reads them a dozen times
def _parameter_fields(cls: type) -> tuple[dataclasses.Field[Any], ...]:
    return tuple(item for item in dataclasses.fields(cls) if item.init)


@functools.cache
def table(cls: type[Config]) -> dict[str, ParamSpec]:
    """The ParamSpec table of a Config: its parameters and its sections', in field order."""
    specs: dict[str, ParamSpec] = {}
    for item in _parameter_fields(cls):
        part = (table(item.metadata[_SECTION]) if _SECTION in item.metadata
                else {item.name: dataclasses.replace(item.metadata[_SPEC], name=item.name)})
        if clash := specs.keys() & part.keys():
            raise TypeError(f"{cls.__name__}: parameter {', '.join(sorted(clash))} twice")
        specs.update(part)
    return specs


def _replaced(config: C, values: Mapping[str, Any]) -> C:
    """``config`` with validated ``values`` in place: the sections holding none are kept as they
    are, the others rebuilt, so the checks of each changed configuration run again and no
    other's (a parameter set costs the controller's sample path its time)."""
    kwargs: dict[str, Any] = {}
    for item in _parameter_fields(type(config)):
        if _SECTION in item.metadata:
            if values.keys() & table(item.metadata[_SECTION]).keys():
                kwargs[item.name] = _replaced(getattr(config, item.name), values)
        elif item.name in values:
            value = values[item.name]
            kwargs[item.name] = item.metadata[_ENUM](value) if _ENUM in item.metadata else value
    return dataclasses.replace(config, **kwargs) if kwargs else config


def _build(cls: type[C], values: Mapping[str, Any]) -> C:
    """``cls`` of complete, validated values (each section built from the same values)."""
    kwargs: dict[str, Any] = {}
    for item in _parameter_fields(cls):
        if _SECTION in item.metadata:
            kwargs[item.name] = _build(item.metadata[_SECTION], values)
        elif _ENUM in item.metadata:
            kwargs[item.name] = item.metadata[_ENUM](values[item.name])
        else:
            kwargs[item.name] = values[item.name]
    return cls(**kwargs)
