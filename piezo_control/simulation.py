"""Offline closed loop: the same stage and controller the nodes run, without ROS.

Timing matches the nodes: at sample k (t_k = k T) the plant's sensor reading y_k goes to the
controller with the reference at t_k; the command u_k is held by the plant over [t_k, t_k+1].
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field, fields, replace
from typing import Any

import numpy as np

from piezo_control.control_laws import STATE_FIELDS, Controller
from piezo_control.parameters import Value
from piezo_control.waveforms import Waveform
from piezo_sim.lugre import BATCH, SCALAR, LuGreParams
from piezo_sim.presets import Preset
from piezo_sim.stage import Stage


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: plant preset, controller parameters, reference and load schedule."""

    preset: Preset
    controller: Mapping[str, Value] | None  # None: open loop, the waveform is the command [V]
    waveform: Waveform
    duration: float  # [s]
    period: float = 1e-3  # [s]
    load_steps: Sequence[tuple[float, float]] = ()  # (time [s], load force [N]) from then on
    seed: int = 0

    @property
    def samples(self) -> int:
        return int(round(self.duration / self.period))


@dataclass
class Run:
    """Per-sample signals of a run; ``state`` holds controller_state's named fields."""

    time: np.ndarray
    reference: np.ndarray
    displacement: np.ndarray  # measured, from the sensor's zero [m]
    command: np.ndarray  # [V]
    load_force: np.ndarray  # [N]
    state: dict[str, np.ndarray] = field(default_factory=dict)


def load_at(load_steps: Sequence[tuple[float, float]], t: Any, xp: Any = SCALAR) -> Any:
    """The load at time t [s] (numpy: t an array of times, the loads at each)."""
    force = 0.0
    for start, value in load_steps:
        force = xp.where(t >= start - 1e-12, value, force)
    return force


def simulate(scenario: Scenario, progress: Callable[[int, int], None] | None = None) -> Run:
    """Run the scenario; open loop (no controller) holds the waveform's value as the command."""
    stage = Stage(scenario.preset, seed=scenario.seed)
    controller = None if scenario.controller is None else Controller(scenario.controller)
    n, period = scenario.samples, scenario.period
    time = np.arange(n) * period  # t_k = k T, as the nodes stamp them
    loads = np.broadcast_to(load_at(scenario.load_steps, time, np), n)
    # One tuple per sample, one array at the end: cheaper than a numpy store per value.
    rows: list[tuple[float, ...]] = []
    for k, (t, load) in enumerate(zip(time.tolist(), loads.tolist())):
        stage.load_force = load
        measured = stage.measure()
        reference = scenario.waveform.evaluate(t)
        if controller is None:
            u = reference.position
            rows.append((math.nan, measured, u))
        else:
            u = controller.step(reference, measured, period)
            rows.append((reference.position, measured, u, *controller.state_values()))
        stage.step(u, period)
        if progress is not None and (k % 1000 == 0 or k == n - 1):
            progress(k + 1, n)
    width = 3 if controller is None else 3 + len(STATE_FIELDS)
    columns = np.array(rows, dtype=float).reshape(n, width).T.copy()
    state = {} if controller is None else dict(zip(STATE_FIELDS, columns[3:]))
    return Run(time=time, reference=columns[0], displacement=columns[1], command=columns[2],
               load_force=np.array(loads), state=state)


def stacked_params(params: Sequence[LuGreParams]) -> LuGreParams:
    """One LuGreParams for a batch: each field one value if all agree, else an array of them."""
    values: dict[str, Any] = {}
    for f in fields(LuGreParams):
        if not f.init:  # derived in __post_init__
            continue
        column = [getattr(p, f.name) for p in params]
        if all(value == column[0] for value in column):
            values[f.name] = column[0]
        elif f.name in ("stiffness", "damping_velocity"):  # Stage.reset and sigma1(v) branch
            raise ValueError(f"a batch shares one {f.name}; got {sorted(set(column))}")
        else:
            values[f.name] = np.array(column, dtype=float)
    return LuGreParams(**values)


def simulate_batch(scenarios: Sequence[Scenario]) -> Run:
    """N closed loops at once on numpy arrays (parameter sweeps, Monte Carlo robustness).

    The stage, the signal chain and the control laws are the scalar code run with xp = BATCH.
    The scenarios may differ in their plant physics (``preset.lugre``: mass, K_E, friction,
    ...; one stiffness) and their load steps; all else must be equal. Returns a Run whose
    columns are (samples, N) arrays (``time`` stays (samples,)): column i equals
    ``simulate(scenarios[i])`` to rounding. Sensor noise, if on, is drawn from one numpy
    generator seeded with the first scenario's seed, so it differs from the scalar runs'.
    """
    first = scenarios[0]
    if first.controller is None:
        raise ValueError("simulate_batch runs closed loops: the scenarios need a controller")
    for other in scenarios[1:]:
        same_preset = replace(other.preset, lugre=first.preset.lugre) == first.preset
        if not same_preset or replace(other, preset=first.preset,
                                      load_steps=first.load_steps) != first:
            raise ValueError("batch scenarios may differ only in preset.lugre and load_steps")
    size, n, period = len(scenarios), first.samples, first.period
    preset = replace(first.preset, lugre=stacked_params([s.preset.lugre for s in scenarios]))
    stage = Stage(preset, seed=first.seed, size=size)
    controller = Controller(first.controller, xp=BATCH)
    time = np.arange(n) * period
    loads = np.stack([np.broadcast_to(load_at(s.load_steps, time, np), n) for s in scenarios],
                     axis=1)
    state = {name: np.empty((n, size)) for name in STATE_FIELDS}
    rows = list(state.values())
    for k, t in enumerate(time.tolist()):  # the same t as simulate's
        stage.load_force = loads[k]
        measured = stage.measure()
        u = controller.step_batch(first.waveform.evaluate(t), measured, period)
        for row, value in zip(rows, controller.state_values()):
            row[k] = value
        stage.step(u, period)
    # reference, measurement and command are in controller_state already
    return Run(time=time, reference=state["reference"].copy(),
               displacement=state["displacement"].copy(), command=state["command"].copy(),
               load_force=loads, state=state)
