"""Offline scans: the coupled stage of several axes (piezo_control.plant.axes) under the
controller of several joints (piezo_control.control.axes) on a scan pattern
(piezo_control.references.scan), without ROS, and the identification of the coupling.

Timing is the single-axis loop's (:mod:`.simulation`): at sample k the sensors' readings go to
the controller with the references at t_k = k T, the commands are held over [t_k, t_k+1]. The
loop steps the very Stage and Controller objects a sample at a time (several objects, not one
kernel: about 40 us a sample for two axes on the machine of docs/scanning.md).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace

import numpy as np

from piezo_control.analysis.scan_coupling import COMMAND, FREQUENCY, PERIODS, coupling_column
from piezo_control.control.axes import MultiAxisController
from piezo_control.params.spec import Value
from piezo_control.plant.axes import MultiAxisPreset, MultiAxisStage
from piezo_control.references.scan import ScanPattern
from piezo_control.references.waveforms import ReferencePoint, approached

APPROACH_TIME = 0.1  # [s] the references leave the rest at 0 for the scan's start over this


@dataclass(frozen=True)
class ScanScenario:
    """One offline scan.

    Parameters
    ----------
    preset : MultiAxisPreset
        The stage.
    controllers : sequence of mapping
        Each axis's controller parameters; a ``learning_period`` of 0 learns the frame.
    pattern : ScanPattern
        The scan (x its first axis, y its second).
    frames : int
        Frames run.
    decoupling : array_like or None, optional
        D of eq. (D1); None: each axis on its own.
    period : float, optional
        T [s]; 1 ms by default.
    seed : int, optional
        Of the sensor noise.
    """

    preset: MultiAxisPreset
    controllers: Sequence[Mapping[str, Value]]
    pattern: ScanPattern
    frames: int
    decoupling: np.ndarray | None = None
    period: float = 1e-3
    seed: int = 0

    @property
    def samples(self) -> int:
        """frames x the frame's samples."""
        return int(round(self.frames * self.pattern.frame_period / self.period))


@dataclass
class ScanRun:
    """Per-sample signals of a scan, a row an axis.

    Parameters
    ----------
    time : numpy.ndarray
        t_k [s].
    reference : numpy.ndarray
        (axes, samples) xm [m].
    displacement : numpy.ndarray
        (axes, samples) the sensors' readings [m].
    position : numpy.ndarray
        (axes, samples) what the sensors see before the signal chain [m] (eq. (C1)).
    command : numpy.ndarray
        (axes, samples) u [V].
    pattern : ScanPattern
        The scan.
    joints : tuple of str
        The axes' names.
    """

    time: np.ndarray
    reference: np.ndarray
    displacement: np.ndarray
    position: np.ndarray
    command: np.ndarray
    pattern: ScanPattern
    joints: tuple[str, ...]


def uncoupled(scenario: ScanScenario) -> ScanScenario:
    """The scenario on the stage without coupling and without its compensation: what the
    axes do on their own (the reference of the coupling error)."""
    return replace(scenario, preset=scenario.preset.uncoupled(), decoupling=None)


def scan_references(pattern: ScanPattern, time: np.ndarray) -> np.ndarray:
    """The scan's references (2, 3, samples), approached from rest at 0 over APPROACH_TIME."""
    points = pattern.points(time)
    for k in np.flatnonzero(time < APPROACH_TIME):
        for axis in range(2):
            points[axis, :, k] = approached(0.0, ReferencePoint(*points[axis, :, k]), time[k],
                                            APPROACH_TIME)
    return points


def simulate_scan(scenario: ScanScenario) -> ScanRun:
    """Run the scan from rest.

    Parameters
    ----------
    scenario : ScanScenario
        The run.

    Returns
    -------
    ScanRun
        ``scenario.samples`` samples of each axis.
    """
    pattern, period = scenario.pattern, scenario.period
    configs = [config if config.get("learning_period") else
               {**config, "learning_period": pattern.frame_period}
               for config in scenario.controllers]
    stage = MultiAxisStage(scenario.preset, scenario.seed)
    controller = MultiAxisController(configs, scenario.decoupling)
    n, axes = scenario.samples, len(scenario.preset.axes)
    time = np.arange(n) * period
    references = scan_references(pattern, time)
    measured, position, command = (np.empty((axes, n)) for _ in range(3))
    for k in range(n):
        readings = stage.measure()
        u = controller.step(references[:, :, k], readings, period)
        measured[:, k], position[:, k], command[:, k] = readings, stage.displacement, u
        stage.step(u, period)
    return ScanRun(time, references[:, 0], measured, position, command, pattern,
                   scenario.preset.joints)


def identify_coupling(preset: MultiAxisPreset, command: float = COMMAND,
                      frequency: float = FREQUENCY, periods: int = PERIODS,
                      period: float = 1e-3) -> np.ndarray:
    """C_hat of eq. (C1) from an open-loop excitation of one axis at a time: axis j under a
    sine of ``command`` [V] at ``frequency`` [Hz] (slow: the coupled mode passes its static
    gain), the others at 0 V, each from rest on a stage of its own; C_hat[i, j] is the
    least-squares slope of sensor i's reading over sensor j's, the first period left out (the
    start from rest; :func:`~.scan_coupling.coupling_column`).

    Parameters
    ----------
    preset : MultiAxisPreset
        The stage.
    command : float, optional
        The sine's amplitude [V].
    frequency : float, optional
        [Hz].
    periods : int, optional
        Of the sine on each axis, > 1.
    period : float, optional
        T [s].

    Returns
    -------
    numpy.ndarray
        C_hat, n x n, unit diagonal.
    """
    n = len(preset.axes)
    samples = int(round(periods / frequency / period))
    sine = command * np.sin(2.0 * np.pi * frequency * np.arange(samples) * period)
    kept = slice(int(round(1.0 / frequency / period)), samples)
    estimate = np.eye(n)
    for j in range(n):
        stage, readings = MultiAxisStage(preset), np.empty((n, samples))
        commands = np.zeros(n)
        for k in range(samples):
            readings[:, k] = stage.measure()
            commands[j] = sine[k]
            stage.step(commands, period)
        estimate[:, j] = coupling_column(readings[:, kept], j)
    return estimate
