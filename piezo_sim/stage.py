"""The simulated stage: LuGre dynamics (eq. (1)-(5)) behind the signal chain, stepped per sample.

The integrator is :func:`piezo_sim.lugre.frozen_step` (backward Euler, L-stable) with
Richardson extrapolation over each sub-step: ``2 * (two half steps) - (one full step)``. That
makes it second order at 3 implicit steps per sub-step; on the Fig. 2 scenario 2 sub-steps per
1 ms period stay within 0.02 % of a Radau reference at rtol 1e-11 (see the tests), where plain
backward Euler needs 10 sub-steps for 0.08 %.
"""

from __future__ import annotations

import random
from functools import partial
from typing import Any

import numpy as np

from piezo_sim.lugre import (
    BATCH,
    SCALAR,
    LuGreParams,
    StepConstants,
    applied_force,
    frozen_step,
    frozen_terms,
    step_constants,
)
from piezo_sim.presets import Preset


def extrapolated_step(
    p: LuGreParams, x: Any, v: Any, z: Any, force: Any, full: StepConstants,
    half: StepConstants, xp: Any = SCALAR,
) -> tuple[Any, Any, Any]:
    """One sub-step of dt, Richardson-extrapolated backward Euler (second order).

    ``force`` is the applied force K_E u - F_L [N]; ``full`` and ``half`` are the step
    constants of dt and dt / 2.
    """
    # The full step and the first half step start from the same state: freeze it once.
    frozen = frozen_terms(p, x, v, z, force, xp)
    x_coarse, v_coarse, z_coarse = frozen_step(full, x, v, z, frozen)
    x_half, v_half, z_half = frozen_step(half, x, v, z, frozen)
    x_fine, v_fine, z_fine = frozen_step(
        half, x_half, v_half, z_half, frozen_terms(p, x_half, v_half, z_half, force, xp))
    return 2.0 * x_fine - x_coarse, 2.0 * v_fine - v_coarse, 2.0 * z_fine - z_coarse


def substep_constants(
    p: LuGreParams, period: float, substeps: int
) -> tuple[StepConstants, StepConstants]:
    """The step constants of one sub-step of ``period`` and of its half, for :func:`advance`."""
    dt = period / substeps
    return step_constants(p, dt), step_constants(p, 0.5 * dt)


def advance(
    p: LuGreParams, state: tuple[Any, Any, Any], volts: Any, load: Any, period: float,
    substeps: int, xp: Any = SCALAR,
    constants: tuple[StepConstants, StepConstants] | None = None,
) -> tuple[Any, Any, Any]:
    """Advance (x, v, z) over one sample period with the actuator voltage held (zero-order hold).

    ``constants``: :func:`substep_constants` of (p, period, substeps), if the caller keeps them.
    """
    full, half = substep_constants(p, period, substeps) if constants is None else constants
    force = applied_force(p, volts, load)  # held over the period
    x, v, z = state
    for _ in range(substeps):
        x, v, z = extrapolated_step(p, x, v, z, force, full, half, xp)
    return x, v, z


class Stage:
    """One simulated axis: command volts in, measured displacement [m] out, one period at a time.

    With ``size`` = N it simulates N independent stages at once on numpy arrays (the same
    equations, ``xp`` = BATCH): ``preset.lugre`` may then hold arrays of N values (e.g. varied
    mass, K_E, friction), ``load_force`` an array of N loads; ``stiffness`` stays one value.
    """

    def __init__(self, preset: Preset, seed: int | None = 0, size: int | None = None) -> None:
        self.preset = preset
        self.params = preset.lugre
        self.chain = preset.chain
        self.substeps = preset.substeps
        if size is None:
            self.xp: Any = SCALAR
            self._gauss = partial(random.Random(seed).gauss, 0.0, 1.0)
        else:
            self.xp = BATCH
            self._gauss = partial(np.random.default_rng(seed).standard_normal, size)
        self.load_force: Any = 0.0
        # substep_constants per period length: the same few periods, stepped at 1 kHz
        self._constants: dict[float, tuple[StepConstants, StepConstants]] = {}
        self.reset()

    def reset(self, command: float = 0.0) -> None:
        """Rest at the static equilibrium of ``command`` [V], no load, bristles relaxed, t = 0."""
        self.time = 0.0
        self.load_force = 0.0
        self.command = command
        k = self.params.stiffness
        force = self.params.force_per_volt * self.actuator_voltage(command)
        x = force / k if k > 0.0 else 0.0 * force
        self.state = (x, 0.0 * x, 0.0 * x)

    def actuator_voltage(self, command: Any) -> Any:
        return self.chain.actuator_voltage(command, self.xp)

    def step(self, command: Any, period: float) -> None:
        """Hold ``command`` [V] for ``period`` [s]."""
        self.command = command
        constants = self._constants.get(period)
        if constants is None:
            constants = self._constants[period] = substep_constants(
                self.params, period, self.substeps)
        self.state = advance(
            self.params, self.state, self.chain.actuator_voltage(command, self.xp),
            self.load_force, period, self.substeps, self.xp, constants,
        )
        self.time += period

    def measure(self) -> Any:
        """The sensor reading now [m], from the sensor's zero (mid-travel on px300)."""
        noise = self._gauss() if self.chain.noisy else 0.0
        return self.chain.measurement(self.state[0], noise, self.xp)

    @property
    def displacement(self) -> Any:
        """True displacement from the sensor's zero [m], without sensor effects."""
        return self.state[0] - self.chain.sensor_zero
