"""A stage of several axes: each axis one of the model family (its own :class:`Stage`, preset
and signal chain), their sensors coupled by eq. (C1)-(C2) (:mod:`.coupling`).

``px300_xy``: two PX300 axes in a flexure XY stage, x (the fast axis of a raster) mounted on y:

- x is ``px300`` as it is;
- y carries x, so its moving mass is 15 % higher (its mode at 170 / sqrt(1.15) = 159 Hz small
  signal) and its stack, a second one of the type, has a 5 % wider loop (``px300`` with
  ``mass+15 hysteresis+5``);
- the flexures' parasitic motion: x moves y's sensor by 2 % of its own motion, y moves x's by
  1 % (C = [[1, 0.01], [0.02, 1]]), the 1-3 % of such stages;
- the coupled mode: the parasitic motion passes through the frame's mode at 300 Hz with
  zeta = 0.05 (a gain of about 10 there), above both axes' own modes.

A single-axis preset stays a :class:`~.presets.Preset`; nothing here changes it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from piezo_control.plant.coupling import Coupling, coupled_modes, sensed
from piezo_control.plant.presets import PX300, Preset, perturbed
from piezo_control.plant.stage import Stage


@dataclass(frozen=True)
class MultiAxisPreset:
    """A stage of several axes.

    Parameters
    ----------
    name : str
        The preset's name (a key of MULTI_AXIS_PRESETS).
    joints : tuple of str
        The axes' joint names, in order.
    axes : tuple of Preset
        Each axis's model, signal chain and sub-steps.
    coupling : Coupling
        Eq. (C1)-(C2), n x n.
    description : str
        One line for people.
    """

    name: str
    joints: tuple[str, ...]
    axes: tuple[Preset, ...]
    coupling: Coupling
    description: str

    def __post_init__(self) -> None:
        if not len(self.joints) == len(self.axes) == self.coupling.axes:
            raise ValueError("a multi-axis preset needs one joint, one preset and one row of"
                             " the coupling matrix per axis")

    def uncoupled(self) -> MultiAxisPreset:
        """The same axes without coupling (C = I): what each axis does on its own."""
        n = len(self.axes)
        identity = tuple(tuple(float(i == j) for j in range(n)) for i in range(n))
        return MultiAxisPreset(f"{self.name}_uncoupled", self.joints, self.axes,
                               Coupling(identity), f"{self.description}, uncoupled")


PX300_XY = MultiAxisPreset(
    name="px300_xy",
    joints=("x", "y"),
    axes=(PX300, perturbed(perturbed(PX300, "mass", 15.0), "hysteresis", 5.0)),
    coupling=Coupling(((1.0, 0.01), (0.02, 1.0)), mode_frequency=300.0, mode_damping=0.05),
    description="two PX300 axes, y carrying x (mass +15 %, loop +5 %), 2 % / 1 % parasitic"
                " motion through a 300 Hz coupled mode",
)
MULTI_AXIS_PRESETS: dict[str, MultiAxisPreset] = {PX300_XY.name: PX300_XY}


def get_multi_axis_preset(name: str) -> MultiAxisPreset:
    """The preset ``name`` of MULTI_AXIS_PRESETS; ValueError lists the known ones."""
    try:
        return MULTI_AXIS_PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown multi-axis preset {name!r}; known:"
                         f" {', '.join(sorted(MULTI_AXIS_PRESETS))}") from None


def is_multi_axis(name: str) -> bool:
    """Whether ``name`` is a multi-axis preset (else a single axis of get_preset)."""
    return name in MULTI_AXIS_PRESETS


class MultiAxisStage:
    """Several simulated axes, coupled: commands in, the sensors' readings out, a period at a
    time.

    Parameters
    ----------
    preset : MultiAxisPreset
        The axes and their coupling.
    seed : int or None, optional
        Of the sensor noise; axis i draws from seed + i. 0 by default.
    """

    def __init__(self, preset: MultiAxisPreset, seed: int | None = 0) -> None:
        self.preset = preset
        self.axes = [Stage(axis, None if seed is None else seed + i)
                     for i, axis in enumerate(preset.axes)]
        n = len(self.axes)
        self._matrix = preset.coupling.array
        self._modes = np.zeros((n, n, 2))
        self._own = np.zeros(n)  # from the sensors' zeros, what drives the modes
        self._absolute, self._sensed = np.zeros(n), np.zeros(n)  # absolute [m]
        self._zeros = np.array([stage.chain.sensor_zero for stage in self.axes])
        self.reset()

    def reset(self) -> None:
        """Every axis at rest at 0 V, the coupled modes settled."""
        for stage in self.axes:
            stage.reset()
        self._read_axes()
        self._modes[:, :, 0] = self._own[np.newaxis, :]
        self._modes[:, :, 1] = 0.0
        sensed(self._matrix, self._modes, self._absolute, self._sensed)

    def _read_axes(self) -> None:
        for i, stage in enumerate(self.axes):
            self._absolute[i] = stage.state[0]
            self._own[i] = stage.displacement

    def step(self, commands: np.ndarray, period: float) -> None:
        """Hold ``commands[i]`` [V] on axis i for ``period`` [s].

        Parameters
        ----------
        commands : numpy.ndarray
            One command an axis [V].
        period : float
            How long they are held [s].
        """
        before = self._own.copy()
        for i, stage in enumerate(self.axes):
            stage.step(float(commands[i]), period)
        self._read_axes()
        coupled_modes(self._matrix, self.preset.coupling.mode_frequency,
                      self.preset.coupling.mode_damping, self._modes, before, self._own, period)
        sensed(self._matrix, self._modes, self._absolute, self._sensed)

    def measure(self) -> np.ndarray:
        """Each axis's sensor reading now [m], from its zero, parasitic motion included."""
        return np.array([stage.measure_at(float(x))
                         for stage, x in zip(self.axes, self._sensed)])

    @property
    def displacement(self) -> np.ndarray:
        """What each sensor sees before the signal chain [m] (eq. (C1)), from its zero."""
        return self._sensed - self._zeros

    @property
    def own_displacement(self) -> np.ndarray:
        """Each axis's own displacement x_i [m] from its sensor's zero, without the others'
        parasitic motion."""
        return self._own.copy()
