"""The simulated stage: one of the model family (:mod:`.models.family`) behind the signal chain,
per sample.

LuGre (eq. (1)-(5)) is integrated by :func:`piezo_control.plant.models.lugre.frozen_step` (backward
Euler, L-stable) with Richardson extrapolation over each sub-step: ``2 * (two half steps) - (one
full step)``. That makes it second order at 3 implicit steps per sub-step, so a few sub-steps per
1 ms period match a stiff reference solver (test/test_core_lugre.py) where plain backward Euler
needs many. The Bouc-Wen and Prandtl-Ishlinskii operators change only on the held voltage's
jumps, exactly, and their mode and the creep are solved exactly over the period
(piezo_control.plant.models.mechanics, piezo_control.plant.models.creep).
"""

from __future__ import annotations

import random
from collections.abc import Callable
from functools import partial

import numpy as np

from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.bouc_wen import hysteresis_after
from piezo_control.plant.models.creep import creep_element
from piezo_control.plant.models.family import (
    BOUC_WEN,
    CREEP,
    CREEP_STATE,
    HYSTERESIS,
    INPUT,
    KIND,
    LUGRE,
    LUGRE_FIELDS,
    MECHANICS,
    PLAY_STATE,
    PRANDTL_ISHLINSKII,
    V,
    X,
    Z,
)
from piezo_control.plant.models.lugre import (
    LuGreConstants,
    StepConstants,
    applied_force,
    constants_of_row,
    frozen_step,
    frozen_terms,
    step_constants,
)
from piezo_control.plant.models.mechanics import mode_step
from piezo_control.plant.models.prandtl_ishlinskii import PLAYS, play
from piezo_control.plant.presets import Preset
from piezo_control.plant.signal_chain import ChainConstants, actuator_voltage, measurement

LuGreState = tuple[float, float, float]  # (x [m], v [m/s], z [m])
State = tuple[float, ...]  # piezo_control.plant.models.family' state layout, STATE_SIZE floats
Plays = tuple[float, float, float, float, float, float, float, float, float]


@compiled
def extrapolated_step(
    p: LuGreConstants, x: float, v: float, z: float, force: float, full: StepConstants,
    half: StepConstants,
) -> LuGreState:
    """One sub-step of dt, Richardson-extrapolated backward Euler (second order).

    ``force`` is the applied force K_E u - F_L [N]; ``full`` and ``half`` are the step
    constants of dt and dt / 2.
    """
    # The full step and the first half step start from the same state: freeze it once.
    frozen = frozen_terms(p, x, v, z, force)
    x_coarse, v_coarse, z_coarse = frozen_step(full, x, v, z, frozen)
    x_half, v_half, z_half = frozen_step(half, x, v, z, frozen)
    x_fine, v_fine, z_fine = frozen_step(
        half, x_half, v_half, z_half, frozen_terms(p, x_half, v_half, z_half, force))
    return 2.0 * x_fine - x_coarse, 2.0 * v_fine - v_coarse, 2.0 * z_fine - z_coarse


@compiled
def advance(
    p: LuGreConstants, state: LuGreState, volts: float, load: float, period: float,
    substeps: int,
) -> LuGreState:
    """Advance (x, v, z) over one sample period with the actuator voltage held (zero-order hold).

    Parameters
    ----------
    p : LuGreConstants
        The LuGre parameters.
    state : tuple of 3 float
        (x [m], v [m/s], z [m]) at the period's start.
    volts : float
        The actuator voltage held [V].
    load : float
        The external load F_L [N].
    period : float
        The sample period [s].
    substeps : int
        Extrapolated sub-steps over it (:func:`extrapolated_step`).

    Returns
    -------
    x, v, z : float
        At the period's end: [m], [m/s], [m].
    """
    dt = period / substeps
    full, half = step_constants(p, dt), step_constants(p, 0.5 * dt)
    force = applied_force(p, volts, load)  # held over the period
    x, v, z = state
    for _ in range(substeps):
        x, v, z = extrapolated_step(p, x, v, z, force, full, half)
    return x, v, z


@compiled
def plays_after(model: np.ndarray, state: State, u: float) -> Plays:
    """The plays p_1..p_9 after the voltage u [V] (PI2); unchanged for the other kinds."""
    p = PLAY_STATE
    if model[KIND] != PRANDTL_ISHLINSKII:
        return (state[p], state[p + 1], state[p + 2], state[p + 3], state[p + 4],
                state[p + 5], state[p + 6], state[p + 7], state[p + 8])
    r = HYSTERESIS + 1 + PLAYS  # the thresholds
    return (play(model[r], u, state[p]), play(model[r + 1], u, state[p + 1]),
            play(model[r + 2], u, state[p + 2]), play(model[r + 3], u, state[p + 3]),
            play(model[r + 4], u, state[p + 4]), play(model[r + 5], u, state[p + 5]),
            play(model[r + 6], u, state[p + 6]), play(model[r + 7], u, state[p + 7]),
            play(model[r + 8], u, state[p + 8]))


@compiled
def effective_voltage(model: np.ndarray, u: float, z: float, plays: Plays) -> float:
    """e [V], what drives the mechanics: u (LuGre), u - h (BW1), w_0 u + sum w_i p_i (PI1)."""
    kind = model[KIND]
    if kind == LUGRE:
        return u
    if kind == BOUC_WEN:
        return u - z
    e = model[HYSTERESIS] * u
    for i in range(PLAYS):
        e += model[HYSTERESIS + 1 + i] * plays[i]
    return e


@compiled
def creep_on(model: np.ndarray) -> bool:
    return model[CREEP] + model[CREEP + 1] + model[CREEP + 2] > 0.0


@compiled
def plant_step(
    model: np.ndarray, chain: ChainConstants, state: State, command: float, load: float,
    period: float, substeps: int,
) -> State:
    """One sample period of the stage: ``command`` [V] through the D/A and amplifier, held.

    ``model`` is piezo_control.plant.models.family.model_constants of any kind, ``state`` its state
    tuple.

    Parameters
    ----------
    model : numpy.ndarray
        The model's constants vector (family.model_constants).
    chain : ChainConstants
        The signal chain.
    state : tuple of float
        The family's state tuple at the period's start (STATE_SIZE floats).
    command : float
        The controller's command [V], held over the period.
    load : float
        The external load F_L [N].
    period : float
        The sample period [s].
    substeps : int
        LuGre's extrapolated sub-steps per period (the other kinds are exact).

    Returns
    -------
    tuple of float
        The state at the period's end.
    """
    u = actuator_voltage(chain, command)
    z = state[Z]
    if model[KIND] == BOUC_WEN:
        z = hysteresis_after(model[HYSTERESIS], model[HYSTERESIS + 1], model[HYSTERESIS + 2],
                             z, state[INPUT], u)
    plays = plays_after(model, state, u)
    drive = effective_voltage(model, u, z, plays)
    c = CREEP_STATE
    c1, c2, c3 = state[c], state[c + 1], state[c + 2]
    if creep_on(model):
        tau = CREEP + 3
        c1, mean1 = creep_element(model[CREEP], model[tau], c1, drive, period)
        c2, mean2 = creep_element(model[CREEP + 1], model[tau + 1], c2, drive, period)
        c3, mean3 = creep_element(model[CREEP + 2], model[tau + 2], c3, drive, period)
        drive += mean1 + mean2 + mean3
    if model[KIND] == LUGRE:
        lugre = constants_of_row(model[LUGRE_FIELDS:MECHANICS])
        x, v, z = advance(lugre, (state[X], state[V], z), drive, load, period, substeps)
    else:
        m = MECHANICS
        x, v = mode_step(model[m], model[m + 2], model[m + 3], state[X], state[V],
                         model[m + 1] * drive - load, period)
    return (x, v, z, u, c1, c2, c3) + plays


@compiled
def rest_state(model: np.ndarray, chain: ChainConstants, command: float) -> State:
    """The static equilibrium of ``command`` [V] with no load: at rest, the hysteresis relaxed
    (bristles and h at 0, the plays at u), the creep settled.

    Parameters
    ----------
    model : numpy.ndarray
        The model's constants vector (family.model_constants).
    chain : ChainConstants
        The signal chain.
    command : float
        The command held [V].

    Returns
    -------
    tuple of float
        The family's state tuple.
    """
    u = actuator_voltage(chain, command)
    plays = (u, u, u, u, u, u, u, u, u)
    drive = effective_voltage(model, u, 0.0, plays)
    c1, c2, c3 = model[CREEP] * drive, model[CREEP + 1] * drive, model[CREEP + 2] * drive
    if creep_on(model):
        drive += c1 + c2 + c3
    if model[KIND] == LUGRE:
        stiffness = model[LUGRE_FIELDS + 8]
        force = model[LUGRE_FIELDS + 7] * drive
        x = force / stiffness if stiffness > 0.0 else 0.0 * force
    else:
        x = model[MECHANICS + 1] * drive / model[MECHANICS + 2]
    return (x, 0.0 * x, 0.0 * x, u, c1, c2, c3) + plays


# Stage's entry points: numba unboxes a plain tuple from Python much faster than a named tuple
# (docs/performance.md), so Stage keeps the chain as a plain tuple and these name it again.

@compiled
def stage_step(model: np.ndarray, chain: tuple[bool | float, ...], state: State,
               command: float, load: float, period: float, substeps: int) -> State:
    """:func:`plant_step` with the chain as a plain tuple of ChainConstants' fields."""
    return plant_step(model, ChainConstants(*chain), state, command, load, period, substeps)


@compiled
def stage_measurement(chain: tuple[bool | float, ...], x: float, noise: float) -> float:
    """:func:`piezo_control.plant.signal_chain.measurement` with the chain as a plain tuple."""
    return measurement(ChainConstants(*chain), x, noise)


@compiled
def stage_step_measured(model: np.ndarray, chain: tuple[bool | float, ...], state: State,
                        command: float, load: float, period: float, substeps: int,
                        noise: float) -> tuple[State, float]:
    """:func:`stage_step`, then :func:`stage_measurement` of the new state: one call."""
    constants = ChainConstants(*chain)
    state = plant_step(model, constants, state, command, load, period, substeps)
    return state, measurement(constants, state[0], noise)


def noise_source(seed: int | None) -> Callable[[], float]:
    """The sensor noise's unit normal draws for ``seed``: one sequence for the plant node and
    the offline loop alike.

    Parameters
    ----------
    seed : int or None
        The sequence's seed; None: from the OS.

    Returns
    -------
    callable () -> float
        Each call the next draw.
    """
    return partial(random.Random(seed).gauss, 0.0, 1.0)


class Stage:
    """One simulated axis: command volts in, measured displacement [m] out, one period at a time.

    Parameters
    ----------
    preset : Preset
        The stage model, its signal chain and its sub-steps.
    seed : int or None, optional
        Of the sensor noise (:func:`noise_source`); 0 by default.

    Attributes
    ----------
    state : tuple of float
        The family's state tuple (x [m] first, absolute).
    load_force : float
        The external load F_L [N] over the next steps.
    """

    def __init__(self, preset: Preset, seed: int | None = 0) -> None:
        self.params = preset.model
        self.chain = preset.chain
        self.substeps = preset.substeps
        self._gauss = noise_source(seed)
        self._noisy = self.chain.noisy  # read every sample: once here, not as a property
        self._model, self._chain = preset.model_constants, tuple(self.chain.constants)
        self.load_force = 0.0
        self.reset()
        # Compile the step (or load it from numba's cache) now, not in the first sample period.
        stage_step(self._model, self._chain, self.state, 0.0, 0.0, 1e-3, self.substeps)
        stage_measurement(self._chain, self.state[0], 0.0)
        stage_step_measured(self._model, self._chain, self.state, 0.0, 0.0, 1e-3,
                            self.substeps, 0.0)

    def reset(self, command: float = 0.0) -> None:
        """Rest at the static equilibrium of ``command`` [V], no load, bristles relaxed.

        Parameters
        ----------
        command : float, optional
            The command held [V]; 0 V by default.
        """
        self.load_force = 0.0
        self.state = rest_state(self._model, self.chain.constants, command)

    def step(self, command: float, period: float) -> None:
        """Hold ``command`` [V] for ``period`` [s].

        Parameters
        ----------
        command : float
            The controller's command [V].
        period : float
            How long it is held [s].
        """
        self.state = stage_step(self._model, self._chain, self.state, float(command),
                                float(self.load_force), float(period), self.substeps)

    def measure(self) -> float:
        """The sensor reading now [m], from the sensor's zero (mid-travel on px300).

        Returns
        -------
        float
            The displacement as the A/D reads it [m], with a noise draw if the sensor is noisy.
        """
        noise = self._gauss() if self._noisy else 0.0
        return stage_measurement(self._chain, self.state[0], noise)

    def measure_at(self, position: float) -> float:
        """The sensor's reading [m] were the axis at the absolute ``position`` [m] (its own plus
        another axis's parasitic motion, piezo_control.plant.coupling): :meth:`measure` of it."""
        noise = self._gauss() if self._noisy else 0.0
        return stage_measurement(self._chain, position, noise)

    def step_and_measure(self, command: float, period: float) -> float:
        """:meth:`step`, then :meth:`measure`, in one compiled call (a sample of the plant).

        Parameters
        ----------
        command : float
            The controller's command [V].
        period : float
            How long it is held [s].

        Returns
        -------
        float
            The sensor reading after the step [m].
        """
        noise = self._gauss() if self._noisy else 0.0
        self.state, reading = stage_step_measured(
            self._model, self._chain, self.state, float(command), float(self.load_force),
            float(period), self.substeps, noise)
        return reading

    @property
    def displacement(self) -> float:
        """True displacement from the sensor's zero [m], without sensor effects."""
        return self.state[0] - self.chain.sensor_zero
