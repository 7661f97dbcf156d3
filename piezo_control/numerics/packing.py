"""A NamedTuple's layout as a float array, written from its field annotations.

numba unboxes an array in one step and a tuple element by element, so the controller keeps its
gains and its state as float arrays (:mod:`piezo_control.control.layout`). A field is a float, an
int, a bool, a fixed-length tuple of them or another NamedTuple; the array holds the leaves in field
order, depth first, an int or a bool as a float (a bool as 1.0 or 0.0). From that order
:func:`layout` writes the compiled unpacking (array to NamedTuple), the compiled storing
(NamedTuple into an array), the packing in Python, the check that every float is finite, and
the size (:mod:`.codegen` makes them a cached module). :func:`replacing` writes a compiled
``_replace`` of some fields, which numba lacks.
"""

from __future__ import annotations

import math
import typing
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from piezo_control.numerics.codegen import generated_module
from piezo_control.numerics.jit import compiled

Leaf = tuple[str, type]  # the access path from the value ("value.pi.kp", "value.notch[1]"), kind
SCALARS = (float, int, bool)


def is_named_tuple(kind: Any) -> bool:
    return isinstance(kind, type) and issubclass(kind, tuple) and hasattr(kind, "_fields")


def field_types(cls: type) -> dict[str, Any]:
    """The annotations of a NamedTuple's fields, resolved."""
    return typing.get_type_hints(cls)


def leaves(kind: Any, path: str) -> Iterator[Leaf]:
    """Every scalar of a value of ``kind`` at ``path``, in the order the array holds them."""
    if kind in SCALARS:
        yield path, kind
    elif is_named_tuple(kind):
        for name, item in field_types(kind).items():
            yield from leaves(item, f"{path}.{name}")
    elif typing.get_origin(kind) is tuple and Ellipsis not in typing.get_args(kind):
        for i, item in enumerate(typing.get_args(kind)):
            yield from leaves(item, f"{path}[{i}]")
    else:
        raise TypeError(f"{path}: a layout holds float, int, bool, fixed-length tuples and"
                        f" NamedTuples, not {kind!r}")


class Names:
    """The globals a generated module calls: one alias per class."""

    def __init__(self) -> None:
        self.values: dict[str, object] = {"compiled": compiled, "math": math, "np": np}

    def alias(self, cls: type) -> str:
        name = cls.__name__
        while self.values.get(name, cls) is not cls:
            name += "_"
        self.values[name] = cls
        return name


def unpacked(kind: Any, source: Iterator[str], names: Names) -> str:
    """The expression of a value of ``kind`` built from the array elements ``source`` yields."""
    if kind is float:
        return next(source)
    if kind is int:
        return f"int({next(source)})"
    if kind is bool:
        return f"{next(source)} != 0.0"
    if is_named_tuple(kind):
        items = [unpacked(item, source, names) for item in field_types(kind).values()]
        return f"{names.alias(kind)}({', '.join(items)})"
    items = [unpacked(item, source, names) for item in typing.get_args(kind)]
    return f"({', '.join(items)},)"


def layout_source(cls: type, stem: str, names: Names) -> str:
    paths = list(leaves(cls, "value"))
    elements = (f"packed[{i}]" for i in range(len(paths)))
    floats = [path for path, kind in paths if kind is float]
    stored = [f"    packed[{i}] = " + (f"1.0 if {path} else 0.0" if kind is bool else path)
              for i, (path, kind) in enumerate(paths)]
    finite = " and ".join(f"math.isfinite({path})" for path in floats) or "True"
    return "\n".join([
        f'"""The layout of {cls.__module__}.{cls.__qualname__}, written by'
        f' piezo_control.numerics.packing\nfrom its field annotations: {len(paths)} floats."""',
        "", "",
        "@compiled",
        f"def unpack_{stem}(packed):",
        f"    return {unpacked(cls, elements, names)}",
        "", "",
        "@compiled",
        f"def store_{stem}(value, packed):",
        *stored,
        "", "",
        "@compiled",
        f"def finite_{stem}(value):",
        f"    return {finite}",
        "", "",
        f"def pack_{stem}(value):",
        f"    return np.array([{', '.join(f'float({path})' for path, _ in paths)}])",
        ""])


@dataclass(frozen=True)
class Layout:
    """The float-array layout of a NamedTuple class (see the module docstring).

    Attributes
    ----------
    cls : type
        The NamedTuple class laid out.
    size : int
        The floats of its array.
    unpack : Callable[[np.ndarray], Any]
        Compiled: the NamedTuple of an array of ``size`` floats.
    store : Callable[[Any, np.ndarray], None]
        Compiled: a NamedTuple's leaves written into an array of ``size`` floats.
    pack : Callable[[Any], np.ndarray]
        Python: a new array of a NamedTuple (each leaf through ``float``).
    finite : Callable[[Any], bool]
        Compiled: every float field (ints and bools aside) is finite.
    """

    cls: type
    size: int
    unpack: Callable[[np.ndarray], Any]
    store: Callable[[Any, np.ndarray], None]
    pack: Callable[[Any], np.ndarray]
    finite: Callable[[Any], bool]


def stem_of(cls: type) -> str:
    return f"{cls.__module__}.{cls.__qualname__}".replace(".", "_")


def layout(cls: type) -> Layout:
    """The layout of the NamedTuple class ``cls`` from its field annotations.

    Parameters
    ----------
    cls : type
        A NamedTuple whose fields are float, int, bool, fixed-length tuples of them, or
        NamedTuples of the same.

    Returns
    -------
    Layout
        Its size and its generated, cached functions.
    """
    stem, names = stem_of(cls), Names()
    source = layout_source(cls, stem, names)
    module = generated_module(f"layout_{stem}", source, names.values)
    return Layout(cls, len(list(leaves(cls, "value"))), getattr(module, f"unpack_{stem}"),
                  getattr(module, f"store_{stem}"), getattr(module, f"pack_{stem}"),
                  getattr(module, f"finite_{stem}"))


def replacing(cls: type, *fields: str) -> Callable[..., Any]:
    """A compiled ``value._replace(**dict(zip(fields, new)))`` as ``f(value, *new)``.

    Parameters
    ----------
    cls : type
        A NamedTuple class.
    *fields : str
        The fields to replace, in the order ``f`` takes their new values.

    Returns
    -------
    Callable
        The compiled function.
    """
    unknown = set(fields) - set(cls._fields)  # type: ignore[attr-defined]
    if unknown:
        raise TypeError(f"{cls.__name__} has no field {', '.join(sorted(unknown))}")
    names = Names()
    stem = f"{stem_of(cls)}__{'_'.join(fields)}"
    items = [name if name in fields else f"_value.{name}"
             for name in cls._fields]  # type: ignore[attr-defined]
    source = "\n".join([
        f'"""{cls.__qualname__} with {", ".join(fields)} replaced, written by'
        ' piezo_control.numerics.packing."""', "", "",
        "@compiled",
        f"def replace_{stem}(_value, {', '.join(fields)}):",
        f"    return {names.alias(cls)}({', '.join(items)})", ""])
    return getattr(generated_module(f"replace_{stem}", source, names.values), f"replace_{stem}")
