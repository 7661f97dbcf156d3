"""The simulated stage: LuGre dynamics (eq. (1)-(5)) behind the signal chain, stepped per sample.

The integrator is :func:`piezo_sim.lugre.frozen_step` (backward Euler, L-stable) with
Richardson extrapolation over each sub-step: ``2 * (two half steps) - (one full step)``. That
makes it second order at 3 implicit steps per sub-step, so a few sub-steps per 1 ms period
match a stiff reference solver (test/test_core_model.py) where plain backward Euler needs many.
"""

from __future__ import annotations

import random
from collections.abc import Callable
from functools import partial

from piezo_sim.jit import compiled
from piezo_sim.lugre import (
    LuGreConstants,
    StepConstants,
    applied_force,
    frozen_step,
    frozen_terms,
    step_constants,
)
from piezo_sim.presets import Preset
from piezo_sim.signal_chain import ChainConstants, actuator_voltage, measurement

State = tuple[float, float, float]  # (x [m], v [m/s], z [m])


@compiled
def extrapolated_step(
    p: LuGreConstants, x: float, v: float, z: float, force: float, full: StepConstants,
    half: StepConstants,
) -> State:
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
    p: LuGreConstants, state: State, volts: float, load: float, period: float, substeps: int
) -> State:
    """Advance (x, v, z) over one sample period with the actuator voltage held (zero-order hold)."""
    dt = period / substeps
    full, half = step_constants(p, dt), step_constants(p, 0.5 * dt)
    force = applied_force(p, volts, load)  # held over the period
    x, v, z = state
    for _ in range(substeps):
        x, v, z = extrapolated_step(p, x, v, z, force, full, half)
    return x, v, z


@compiled
def plant_step(
    p: LuGreConstants, chain: ChainConstants, state: State, command: float, load: float,
    period: float, substeps: int,
) -> State:
    """One sample period of the stage: ``command`` [V] through the D/A and amplifier, held."""
    return advance(p, state, actuator_voltage(chain, command), load, period, substeps)


@compiled
def rest_state(p: LuGreConstants, chain: ChainConstants, command: float) -> State:
    """The static equilibrium of ``command`` [V] with no load: at rest, bristles relaxed."""
    force = p.force_per_volt * actuator_voltage(chain, command)
    x = force / p.stiffness if p.stiffness > 0.0 else 0.0 * force
    return x, 0.0 * x, 0.0 * x


# Stage's entry points: numba unboxes a plain tuple from Python much faster than a named tuple
# (docs/performance.md), so Stage keeps its constants as plain tuples and these name them again.

@compiled
def stage_step(p: tuple[float, ...], chain: tuple[bool | float, ...], state: State,
               command: float, load: float, period: float, substeps: int) -> State:
    """:func:`plant_step` with the constants as plain tuples of LuGreConstants' and
    ChainConstants' fields."""
    return plant_step(LuGreConstants(*p), ChainConstants(*chain), state, command, load, period,
                      substeps)


@compiled
def stage_measurement(chain: tuple[bool | float, ...], x: float, noise: float) -> float:
    """:func:`piezo_sim.signal_chain.measurement` with the chain as a plain tuple."""
    return measurement(ChainConstants(*chain), x, noise)


def noise_source(seed: int | None) -> Callable[[], float]:
    """The sensor noise's unit normal draws for ``seed``: one sequence for the plant node and
    the offline loop alike."""
    return partial(random.Random(seed).gauss, 0.0, 1.0)


class Stage:
    """One simulated axis: command volts in, measured displacement [m] out, one period at a time."""

    def __init__(self, preset: Preset, seed: int | None = 0) -> None:
        self.params = preset.lugre
        self.chain = preset.chain
        self.substeps = preset.substeps
        self._gauss = noise_source(seed)
        self._noisy = self.chain.noisy  # read every sample: once here, not as a property
        self._params, self._chain = tuple(self.params.constants), tuple(self.chain.constants)
        self.load_force = 0.0
        self.reset()
        # Compile the step (or load it from numba's cache) now, not in the first sample period.
        stage_step(self._params, self._chain, self.state, 0.0, 0.0, 1e-3, self.substeps)
        stage_measurement(self._chain, self.state[0], 0.0)

    def reset(self, command: float = 0.0) -> None:
        """Rest at the static equilibrium of ``command`` [V], no load, bristles relaxed."""
        self.load_force = 0.0
        self.state = rest_state(self.params.constants, self.chain.constants, command)

    def step(self, command: float, period: float) -> None:
        """Hold ``command`` [V] for ``period`` [s]."""
        self.state = stage_step(self._params, self._chain, self.state, float(command),
                                float(self.load_force), float(period), self.substeps)

    def measure(self) -> float:
        """The sensor reading now [m], from the sensor's zero (mid-travel on px300)."""
        noise = self._gauss() if self._noisy else 0.0
        return stage_measurement(self._chain, self.state[0], noise)

    @property
    def displacement(self) -> float:
        """True displacement from the sensor's zero [m], without sensor effects."""
        return self.state[0] - self.chain.sensor_zero
