"""The parameter file `piezo tune` writes: every controller parameter of the design, each with
a comment of where its value came from, under ``/**/controller`` (any namespace)."""

from __future__ import annotations

import math
from pathlib import Path

from piezo_control.tuning.design import Design


def yaml_value(value: object) -> str:
    """A value as YAML that every loader (PyYAML's 1.1, rcl's) reads back as its type: a float
    always with a point in its mantissa, the shortest digits that read back as the same float
    (the file reproduces the design bit for bit)."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ValueError(f"a parameter file holds finite numbers, got {value}")
        text = repr(value)
        mantissa, _, exponent = text.partition("e")
        if "." not in mantissa:
            mantissa += ".0"
        return f"{mantissa}e{exponent}" if exponent else mantissa
    if isinstance(value, int):
        return str(value)
    return str(value)


def parameter_text(design: Design, source: str, node: str = "/**/controller") -> str:
    """The file's text: a header naming ``source`` (the record), then each parameter.

    Parameters
    ----------
    design : Design
        The tune's design.
    source : str
        What it was identified from, for the header.
    node : str, optional
        The node section; ``/**/controller`` by default.

    Returns
    -------
    str
    """
    stage = design.stage
    lines = [f"# `piezo tune` from {source}: the adaptive law eq. (15)-(17), the feedforward of",
             f"# the best-fitting model, the learning eq. (L1)-(L5). Identified: first mode"
             f" {stage.frequency:.1f} Hz,", f"# damping {stage.damping:.3f}, sensor noise"
             f" {stage.noise * 1e9:.1f} nm. docs/tuning.md says how each value is designed.",
             f"{node}:", "  ros__parameters:"]
    width = max(len(name) + len(yaml_value(value)) for name, value in design.parameters.items())
    for name, value in design.parameters.items():
        entry = f"{name}: {yaml_value(value)}"
        lines.append(f"    {entry:<{width + 2}}  # {design.reasons[name]}")
    return "\n".join(lines) + "\n"


def write_parameter_file(design: Design, path: Path, source: str) -> Path:
    """Write :func:`parameter_text` to ``path``.

    Parameters
    ----------
    design : Design
        The tune's design.
    path : pathlib.Path
        The file.
    source : str
        What it was identified from.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    path.write_text(parameter_text(design, source))
    return path
