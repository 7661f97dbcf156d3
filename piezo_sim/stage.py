"""The simulated stage: LuGre dynamics (eq. (1)-(5)) behind the signal chain, stepped per sample.

The integrator is :func:`piezo_sim.lugre.implicit_step` (backward Euler, L-stable) with
Richardson extrapolation over each sub-step: ``2 * (two half steps) - (one full step)``. That
makes it second order at 3 implicit steps per sub-step; on the Fig. 2 scenario 2 sub-steps per
1 ms period stay within 0.02 % of a Radau reference at rtol 1e-11 (see the tests), where plain
backward Euler needs 10 sub-steps for 0.08 %.
"""

from __future__ import annotations

import random
from typing import Any

from piezo_sim.lugre import SCALAR, LuGreParams, frozen_terms, implicit_step
from piezo_sim.presets import Preset


def extrapolated_step(
    p: LuGreParams, x: Any, v: Any, z: Any, volts: Any, load: Any, dt: float, xp: Any = SCALAR
) -> tuple[Any, Any, Any]:
    """One sub-step of dt, Richardson-extrapolated backward Euler (second order)."""
    # The full step and the first half step start from the same state: freeze it once.
    frozen = frozen_terms(p, x, v, z, volts, load, xp)
    coarse = implicit_step(p, x, v, z, volts, load, dt, xp, frozen)
    half = implicit_step(p, x, v, z, volts, load, 0.5 * dt, xp, frozen)
    fine = implicit_step(p, *half, volts, load, 0.5 * dt, xp)
    return (
        2.0 * fine[0] - coarse[0],
        2.0 * fine[1] - coarse[1],
        2.0 * fine[2] - coarse[2],
    )


def advance(
    p: LuGreParams, state: tuple[Any, Any, Any], volts: Any, load: Any, period: float,
    substeps: int, xp: Any = SCALAR,
) -> tuple[Any, Any, Any]:
    """Advance (x, v, z) over one sample period with the actuator voltage held (zero-order hold)."""
    dt = period / substeps
    for _ in range(substeps):
        state = extrapolated_step(p, *state, volts, load, dt, xp)
    return state


class Stage:
    """One simulated axis: command volts in, measured displacement [m] out, one period at a time."""

    def __init__(self, preset: Preset, seed: int | None = 0) -> None:
        self.preset = preset
        self.params = preset.lugre
        self.chain = preset.chain
        self.substeps = preset.substeps
        self._rng = random.Random(seed)
        self.load_force = 0.0
        self.reset()

    def reset(self, command: float = 0.0) -> None:
        """Rest at the static equilibrium of ``command`` [V], no load, bristles relaxed, t = 0."""
        self.time = 0.0
        self.load_force = 0.0
        self.command = command
        k = self.params.stiffness
        force = self.params.force_per_volt * self.actuator_voltage(command)
        self.state = (force / k if k > 0.0 else 0.0, 0.0, 0.0)

    def actuator_voltage(self, command: float) -> float:
        return self.chain.actuator_voltage(command)

    def step(self, command: float, period: float) -> None:
        """Hold ``command`` [V] for ``period`` [s]."""
        self.command = command
        self.state = advance(
            self.params, self.state, self.actuator_voltage(command), self.load_force, period,
            self.substeps,
        )
        self.time += period

    def measure(self) -> float:
        """The sensor reading now [m], from the sensor's zero (mid-travel on px300)."""
        noise = self._rng.gauss(0.0, 1.0) if self.chain.noisy else 0.0
        return self.chain.measurement(self.state[0], noise)

    @property
    def displacement(self) -> float:
        """True displacement from the sensor's zero [m], without sensor effects."""
        return self.state[0] - self.chain.sensor_zero
