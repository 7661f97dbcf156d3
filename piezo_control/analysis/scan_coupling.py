"""The coupling C_hat of eq. (C1) from a record that drives one axis at a time (the others at
0 V): C_hat[i, j] is the least-squares slope of sensor i's reading over sensor j's while only
axis j is driven, its first period left out (the start from rest). The offline
identification (:func:`~.scan_simulation.identify_coupling`) and `piezo identify` on an open-loop
bag of such a program (:func:`coupling_excitation`) fit it alike (:func:`coupling_column`).
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path

import numpy as np

from piezo_control.plant.axes import MultiAxisStage

COMMAND = 3.0  # [V] the sine's amplitude on the driven axis
FREQUENCY = 2.0  # [Hz] slow: the coupled mode passes its static gain
PERIODS = 3  # of the sine on each axis, the first left out
REST = 0.5  # [s] of 0 V on every axis after each axis's sine


def coupling_column(readings: np.ndarray, axis: int) -> np.ndarray:
    """Column ``axis`` of C_hat from ``readings`` (axes, samples) while only ``axis`` is driven:
    each sensor's slope over the driven one's (means removed), 1 on the diagonal."""
    driven = readings[axis] - readings[axis].mean()
    column = np.ones(readings.shape[0])
    for i in range(readings.shape[0]):
        if i != axis:
            other = readings[i] - readings[i].mean()
            column[i] = float(driven @ other / (driven @ driven))
    return column


def coupling_excitation(axes: int, period: float = 1e-3, command: float = COMMAND,
                        frequency: float = FREQUENCY, periods: int = PERIODS,
                        rest: float = REST) -> np.ndarray:
    """The open-loop program (axes, samples) [V]: each axis in turn a sine of ``command`` at
    ``frequency`` for ``periods`` periods, the others at 0 V, then ``rest`` of 0 V on all."""
    sine = command * np.sin(2.0 * np.pi * frequency
                            * np.arange(int(round(periods / frequency / period))) * period)
    section = sine.size + int(round(rest / period))
    program = np.zeros((axes, axes * section))
    for j in range(axes):
        program[j, j * section:j * section + sine.size] = sine
    return program


def coupling_from_record(readings: np.ndarray, commands: np.ndarray, period: float,
                         frequency: float = FREQUENCY) -> np.ndarray:
    """C_hat from a record of ``readings`` (axes, samples) [m] under ``commands`` (axes,
    samples) [V], each held over the step after its sample: for each axis j, from its first
    to its last nonzero command while every other axis holds 0 V, a period of ``frequency``
    [Hz] at sample ``period`` [s] left out.

    Raises
    ------
    ValueError
        An axis never driven alone for more than that period.
    """
    axes = readings.shape[0]
    settle = int(round(1.0 / frequency / period))
    estimate = np.eye(axes)
    for j in range(axes):
        alone = (commands[j] != 0.0) & np.all(np.delete(commands, j, axis=0) == 0.0, axis=0)
        driven = np.flatnonzero(alone)
        if driven.size == 0 or driven[-1] + 1 - driven[0] <= settle or not np.all(
                np.delete(commands, j, axis=0)[:, driven[0]:driven[-1] + 1] == 0.0):
            raise ValueError(f"axis {j} is not driven alone for more than {1.0 / frequency:g} s"
                             " (the others at 0 V): no excitation of one axis at a time")
        estimate[:, j] = coupling_column(readings[:, driven[0] + settle:driven[-1] + 1], j)
    return estimate


def excited_readings(stage: MultiAxisStage, program: np.ndarray, period: float) -> np.ndarray:
    """The sensors' readings (axes, samples) [m] of ``stage`` under ``program`` (axes, samples)
    [V], each command held over the step after its sample (the plant's timing)."""
    readings = np.empty(program.shape)
    for k in range(program.shape[1]):
        readings[:, k] = stage.measure()
        stage.step(program[:, k], period)
    return readings


def write_coupling_file(path: Path, joints: Sequence[str], coupling: np.ndarray) -> None:
    """The controller's parameter file of ``joints`` and ``coupling`` (C_hat, row-major)."""
    import yaml

    values = {"joints": list(joints), "coupling": [float(c) for c in coupling.ravel()]}
    path.write_text("# Fitted by `piezo identify` to an open-loop record driving one axis at a"
                    " time: the coupling of eq. (C1).\n"
                    + yaml.safe_dump({"/**/controller": {"ros__parameters": values}},
                                     sort_keys=False))
