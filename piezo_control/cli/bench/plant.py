"""`piezo bench plant`: CPU per simulated 1 ms period of each preset's stage, with the package's
extrapolated integrator and with plain backward Euler (NAIVE_SUBSTEPS sub-steps)."""

from __future__ import annotations

import argparse
import time
from collections.abc import Callable

import numpy as np

from piezo_control.cli.bench.common import PERIOD, finish
from piezo_control.numerics.jit import compiled
from piezo_control.plant.models.lugre import (
    LuGreConstants,
    applied_force,
    frozen_step,
    frozen_terms,
    step_constants,
)
from piezo_control.plant.presets import PRESETS
from piezo_control.plant.signal_chain import ChainConstants, actuator_voltage
from piezo_control.plant.stage import Stage, State

NAIVE_SUBSTEPS = 10  # sub-steps of plain backward Euler per period (0.08 % error on Fig. 2)


def cpu_per_period(step: Callable[[float], None], periods: int) -> float:
    """CPU microseconds per simulated period, driving a 1 Hz full-range sine command."""
    commands = [5.0 * np.sin(2.0 * np.pi * k * PERIOD) for k in range(periods)]
    start = time.process_time()
    for u in commands:
        step(u)
    return (time.process_time() - start) / periods * 1e6


@compiled
def naive_period(p: tuple[float, ...], chain: tuple[bool | float, ...], state: State,
                 command: float, load: float) -> State:
    """Stage.step's period (plain tuples in, as piezo_control.plant.stage.stage_step's) with plain
    backward Euler, NAIVE_SUBSTEPS sub-steps, no extrapolation: the rows compare the
    integrators only."""
    lugre = LuGreConstants(*p)
    constants = step_constants(lugre, PERIOD / NAIVE_SUBSTEPS)
    force = applied_force(lugre, actuator_voltage(ChainConstants(*chain), command), load)
    x, v, z = state[0], state[1], state[2]
    for _ in range(NAIVE_SUBSTEPS):
        x, v, z = frozen_step(constants, x, v, z, frozen_terms(lugre, x, v, z, force))
    return (x, v, z) + state[3:]


def naive_step(stage: Stage) -> Callable[[float], None]:
    """Stage.step and Stage.measure with :func:`naive_period` in place of the integrator."""
    p, chain = tuple(stage.params.constants), tuple(stage.chain.constants)

    def step(command: float) -> None:
        stage.state = naive_period(p, chain, stage.state, command, stage.load_force)
        stage.measure()
    return step


def run(args: argparse.Namespace) -> int:
    rows = []
    for name in ("paper", "px300"):  # the LuGre presets: the naive rows are LuGre's
        preset = PRESETS[name]
        stage = Stage(preset)

        def ours(command: float, stage: Stage = stage) -> None:
            stage.step(command, PERIOD)
            stage.measure()

        rows.append({"preset": name, "integrator": f"extrapolated BE x{preset.substeps}",
                     "us_per_period": cpu_per_period(ours, args.periods), "target_us": 20.0})
        rows.append({"preset": name, "integrator": f"naive BE x{NAIVE_SUBSTEPS}",
                     "us_per_period": cpu_per_period(naive_step(Stage(preset)), args.periods),
                     "target_us": 20.0})
    return finish("plant", rows, args.json)
