"""Parameters: the spec of every tunable number (:class:`ParamSpec`: default, unit,
description, range, choices) and the all-or-nothing validation of a set of values against a
node's table of them (:func:`validated`). The typed configurations built from the specs are
:mod:`piezo_control.params.config`'s.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

Value = float | int | str | bool

BIG = 1e12  # ranges wide enough for any plausible SI gain, finite so NaN/inf stay excluded


@dataclass(frozen=True)
class ParamSpec:
    """One tunable number (or string, bool, list) of a node: what ``ros2 param describe`` shows
    and what a set is validated against.

    Parameters
    ----------
    name : str
        The parameter's name (a Config field's name; "" until :func:`table` names it).
    default : float, int, str, bool or list
        Its default value, whose type is the parameter's (:attr:`kind`); SI units.
    unit : str
        Its unit, e.g. ``"m"``, ``"V"``, ``"Hz"``; "" for none.
    description : str
        What it does, for ``ros2 param describe`` and docs/interface.md.
    low, high : float or None, optional
        The inclusive range of a number, in ``unit``; None: unbounded on that side.
    choices : tuple of str or None, optional
        The values a string takes; None: any.
    read_only : bool, optional
        Fixed when the node starts: a set while it runs is refused.
    """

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
        """The parameter's type: the default's (float, int, str, bool or list)."""
        return type(self.default)

    def describe(self) -> str:
        """Description with unit and range, as shown by ``ros2 param describe``.

        Returns
        -------
        str
            ``description [unit]; one of ...; range [low, high]``, each part where it applies.
        """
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
        """What the parameter takes, for an error message: its type, choices or range, unit.

        Returns
        -------
        str
            E.g. ``"a float in [0, 1e+12] V/m"`` or ``"one of pi, adaptive"``.
        """
        if self.choices:
            return f"one of {', '.join(self.choices)}"
        text = f"a {self.kind.__name__}"
        if self.low is not None or self.high is not None:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            text += f" in [{low}, {high}]"
        return f"{text} {self.unit}".rstrip()

    def validate(self, value: Any) -> Value:
        """The value as stored, or ValueError saying why it is refused.

        Parameters
        ----------
        value : object
            The value asked for; an int is taken for a float and a whole float for an int.

        Returns
        -------
        float, int, str, bool or list
            ``value`` as the parameter's type.

        Raises
        ------
        ValueError
            Another type, a choice not offered, a non-finite number or one out of range; the
            message names the parameter.
        """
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
    """Validate a whole set of changes; one bad value refuses them all (atomic set).

    Parameters
    ----------
    table : mapping of str to ParamSpec
        The node's parameters (:func:`table`).
    changes : mapping of str to value
        The values asked for, by parameter name.
    allow_read_only : bool, optional
        Take read-only parameters too (at launch); by default they are refused.

    Returns
    -------
    dict of str to value
        The changes as stored (:meth:`ParamSpec.validate`).

    Raises
    ------
    ValueError
        An unknown parameter, a read-only one not allowed, or a value refused; it names the
        parameter.
    """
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
    """Every parameter's default.

    Parameters
    ----------
    table : mapping of str to ParamSpec
        The node's parameters (:func:`table`).

    Returns
    -------
    dict of str to value
        The defaults by parameter name.
    """
    return {name: spec.default for name, spec in table.items()}
