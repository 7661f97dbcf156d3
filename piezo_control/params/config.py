"""Typed configurations built from parameter specs.

A configuration (:class:`Config`) is a frozen dataclass whose fields are parameters, each
declared with :func:`parameter` (default, unit, description, range: its
:class:`~piezo_control.params.spec.ParamSpec`), or sections, other configurations declared with
:func:`section` (one control law's, say). Its :func:`table` is the node's ParamSpec table: the
nodes build their ROS parameter descriptors from it and the core validates with it, so a value
refused by ``ros2 param set`` is refused offline with the same reason. A configuration is built
once per accepted set of values; the code reads its attributes, typed (a choice is an enum
member), never a mapping of names.
"""

from __future__ import annotations

import dataclasses
import functools
from collections.abc import Collection, Mapping
from dataclasses import field
from enum import Enum
from typing import Any, TypeVar

from piezo_control.params.spec import ParamSpec, Value, defaults, validated

_SPEC, _ENUM, _SECTION = "spec", "enum", "section"  # what a field's metadata holds


def parameter(default: Any, unit: str, description: str, low: float | None = None,
              high: float | None = None, *, choices: tuple[str, ...] | None = None,
              read_only: bool = False) -> Any:
    """A field of a Config that is a parameter of the same name. An Enum default makes the field
    that enum, its members' values the choices; a list default is copied for each Config.

    Parameters
    ----------
    default : float, int, str, bool, list or Enum
        The default value (SI units).
    unit, description, low, high, choices, read_only
        As :class:`ParamSpec`'s.

    Returns
    -------
    dataclasses.Field
        The field, its :class:`ParamSpec` in its metadata.
    """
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
    """A field of a Config that is another Config (its parameters join the table in place).

    Parameters
    ----------
    config : type of Config
        The section's configuration; its defaults are the field's default.

    Returns
    -------
    dataclasses.Field
        The field.
    """
    return field(default_factory=config, metadata={_SECTION: config})


C = TypeVar("C", bound="Config")


class Config:
    """Base of the typed configurations (see the module docstring). Subclasses are frozen
    dataclasses; their ``__post_init__`` checks what one parameter's range cannot (a pair of
    limits, a combination) and raises ValueError, so no invalid configuration exists."""

    @classmethod
    def of(cls: type[C], values: Mapping[str, Any] | None = None) -> C:
        """The configuration of ``values`` over the defaults, validated; read-only parameters
        may be given (as at launch).

        Parameters
        ----------
        values : mapping of str to value, optional
            Parameter values by name; None or absent ones: the defaults.

        Returns
        -------
        Config
            An instance of the class it is called on.

        Raises
        ------
        ValueError
            A value refused (:func:`validated`) or a combination refused by the class.
        """
        specs = table(cls)
        return _build(cls, {**defaults(specs), **validated(specs, values or {}, True)})

    def with_changes(self: C, changes: Mapping[str, Any]) -> C:
        """This configuration after one set request: validated, read-only parameters refused,
        the other values kept. ValueError (naming the parameter) refuses the whole set.

        Parameters
        ----------
        changes : mapping of str to value
            The values asked for, by parameter name.

        Returns
        -------
        Config
            A new configuration of the same class (this one if nothing changed).

        Raises
        ------
        ValueError
            A value or a combination refused, or a read-only parameter given.
        """
        return _replaced(self, validated(table(type(self)), changes))

    def values(self, names: Collection[str] | None = None) -> dict[str, Value]:
        """Every parameter by name, as ROS holds it (a choice as its string).

        Parameters
        ----------
        names : collection of str, optional
            Only these parameters (the sections holding none are not looked at); None: all.

        Returns
        -------
        dict of str to value
            Its sections' parameters included, in field order.
        """
        out: dict[str, Value] = {}
        for item in _parameter_fields(type(self)):
            if _SECTION in item.metadata:
                if names is None or not table(item.metadata[_SECTION]).keys().isdisjoint(names):
                    out.update(getattr(self, item.name).values(names))
            elif names is None or item.name in names:
                value = getattr(self, item.name)
                out[item.name] = value.value if isinstance(value, Enum) else value
        return out


def changes_said(old: Config, new: Config, names: Collection[str] | None = None) -> str | None:
    """An accepted set as one line for the log: ``k1: 11.0 -> 12.0, mode: pi -> adaptive``.

    Parameters
    ----------
    old, new : Config
        The configuration before and after the set.
    names : collection of str, optional
        The parameters the set gave, the only ones :meth:`Config.with_changes` changes: only
        they are compared (a storm's sets of two gains then skip the whole configuration's
        values); None: all.

    Returns
    -------
    str or None
        Each parameter whose value changed, ``name: old -> new``, in field order; None if none.
    """
    before = old.values(names)
    said = [f"{name}: {_said(before[name])} -> {_said(value)}"
            for name, value in new.values(names).items() if value != before[name]]
    return ", ".join(said) or None


def _said(value: Value) -> str:
    return repr(value) if isinstance(value, float) else str(value)


@functools.cache  # a parameter set reads them a dozen times
def _parameter_fields(cls: type) -> tuple[dataclasses.Field[Any], ...]:
    return tuple(item for item in dataclasses.fields(cls) if item.init)


@functools.cache
def table(cls: type[Config]) -> dict[str, ParamSpec]:
    """The ParamSpec table of a Config: its parameters and its sections', in field order.

    Parameters
    ----------
    cls : type of Config
        The configuration.

    Returns
    -------
    dict of str to ParamSpec
        Each parameter's spec by name.

    Raises
    ------
    TypeError
        Two fields (of the class or its sections) declare the same parameter.
    """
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
