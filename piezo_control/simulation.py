"""Offline closed loop: the same stage and controller the nodes run, without ROS.

Timing matches the nodes: at sample k (t_k = k T) the plant's sensor reading y_k goes to the
controller with the reference at t_k; the command u_k is held by the plant over [t_k, t_k+1].
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from piezo_control.control_laws import STATE_FIELDS, Controller
from piezo_control.parameters import Value
from piezo_control.waveforms import Waveform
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


def load_at(load_steps: Sequence[tuple[float, float]], t: float) -> float:
    force = 0.0
    for start, value in load_steps:
        if t >= start - 1e-12:
            force = value
    return force


def simulate(scenario: Scenario, progress: Callable[[int, int], None] | None = None) -> Run:
    """Run the scenario; open loop (no controller) holds the waveform's value as the command."""
    stage = Stage(scenario.preset, seed=scenario.seed)
    controller = None if scenario.controller is None else Controller(scenario.controller)
    n, period = scenario.samples, scenario.period
    columns = {name: np.empty(n) for name in ("time", "reference", "displacement", "command",
                                              "load_force")}
    state = {} if controller is None else {name: np.empty(n) for name in STATE_FIELDS}
    for k in range(n):
        t = k * period
        stage.load_force = load_at(scenario.load_steps, t)
        measured = stage.measure()
        reference = scenario.waveform.evaluate(t)
        if controller is None:
            u, target = reference.position, float("nan")
        else:
            u, target = controller.step(reference, measured, period), reference.position
            for name, value in controller.state().items():
                state[name][k] = value
        for name, value in (("time", t), ("reference", target), ("displacement", measured),
                            ("command", u), ("load_force", stage.load_force)):
            columns[name][k] = value
        stage.step(u, period)
        if progress is not None and (k % 1000 == 0 or k == n - 1):
            progress(k + 1, n)
    return Run(**columns, state=state)
