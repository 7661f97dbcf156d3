"""The ROS parameter file `piezo identify` writes: the fits the controller takes as its
parameters (:mod:`.acceptance`), each with a comment of how well it fits, and a comment for
each left out saying why."""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

from piezo_control.analysis.identify.acceptance import ParameterSet, parameter_set
from piezo_control.analysis.identify.dynamics import Identification
from piezo_control.analysis.identify.friction import LuGreFit
from piezo_control.analysis.identify.hysteresis import HysteresisFit


def write_parameter_file(result: Identification, path: Path, node: str = "/**/controller",
                         hysteresis: HysteresisFit | None = None, lugre: LuGreFit | None = None,
                         notch: dict[str, float] | None = None,
                         left_out: Mapping[str, str] | None = None) -> ParameterSet:
    """A ROS parameter file that seeds the adaptive controller's initial estimates, with
    ``hysteresis`` and ``lugre`` its feedforward's parameters (and ``feedforward`` the one that
    explains the record best, where the controller takes it) and with ``notch`` its output
    path's notch (from the identified resonance, Resonance.notch_parameters). Only what the
    controller takes is written (:func:`.acceptance.parameter_set`).

    Parameters
    ----------
    result : Identification
        Eq. (10)'s fit: the initial estimates.
    path : pathlib.Path
        The YAML file written.
    node : str, optional
        The file's node section; ``/**/controller`` by default.
    hysteresis : HysteresisFit or None, optional
        Its feedforward parameters too.
    lugre : LuGreFit or None, optional
        Its feedforward parameters too.
    notch : dict of str to float or None, optional
        ``notch_frequency`` [Hz] and ``notch_quality`` too.
    left_out : mapping of str to str or None, optional
        What was left out before (a fit refused, RecordFit.refused) and why: said in the file.

    Returns
    -------
    ParameterSet
        What was written, what was left out and why.
    """
    import yaml

    chosen = parameter_set(result, hysteresis, lugre, notch, left_out)
    header = "# Fitted by `piezo identify` to an open-loop record.\n" + "".join(
        f"# {line}\n" for line in chosen.comments) + "".join(
        f"# Left out: {name}: {why}\n" for name, why in chosen.left_out.items())
    body = yaml.safe_dump({node: {"ros__parameters": chosen.values}}, sort_keys=False)
    path.write_text(header + body)
    return chosen
