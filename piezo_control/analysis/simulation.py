"""Offline closed loop: the same stage and controller the nodes run, without ROS.

Timing matches the nodes: at sample k (t_k = k T) the plant's sensor reading y_k goes to the
controller with the reference at t_k; the command u_k is held by the plant over [t_k, t_k+1].

The loop over the samples is one compiled kernel (:func:`closed_loop`) of the functions the
nodes call through Stage and Controller (piezo_control.plant.stage, signal_chain, models;
piezo_control.control.controller, laws, waveforms); a batch runs that kernel once per scenario.
"""

from __future__ import annotations

import math
import os
from collections.abc import Mapping, Sequence
from concurrent.futures import ThreadPoolExecutor
from dataclasses import dataclass, field, replace
from functools import lru_cache

import numpy as np

from piezo_control.control.controller import Controller
from piezo_control.control.layout import ControlGains, ControllerState
from piezo_control.control.step import controller_step, state_values
from piezo_control.numerics.jit import compiled, compiled_nogil
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.params.spec import Value
from piezo_control.plant.load_schedule import LoadSteps, load_at
from piezo_control.plant.presets import Preset
from piezo_control.plant.signal_chain import ChainConstants, measurement
from piezo_control.plant.stage import noise_source, plant_step, rest_state
from piezo_control.references.waveforms import ReferencePoint, Waveform, WaveShape, reference_point


@dataclass(frozen=True)
class Scenario:
    """One closed-loop run: plant preset, controller parameters, reference and load schedule.

    Parameters
    ----------
    preset : Preset
        The plant.
    controller : mapping of str to value, or None
        The controller's parameters (SI units) over its defaults; None: open loop, the
        waveform is the command [V].
    waveform : Waveform
        The reference xm [m] (the command [V] open loop).
    duration : float
        [s].
    period : float, optional
        The sample period T [s]; 1 ms by default.
    load_steps : sequence of (float, float), optional
        (time [s], load force F_L [N]) from then on; none by default.
    seed : int, optional
        Of the sensor noise; 0 by default.
    """

    preset: Preset
    controller: Mapping[str, Value] | None  # None: open loop, the waveform is the command [V]
    waveform: Waveform
    duration: float  # [s]
    period: float = 1e-3  # [s]
    load_steps: LoadSteps = ()  # (time [s], load force [N]) from then on
    seed: int = 0

    @property
    def samples(self) -> int:
        """The samples of the run: duration / period, rounded."""
        return int(round(self.duration / self.period))


@dataclass
class Run:
    """Per-sample signals of a run; ``state`` holds controller_state's named fields.

    Parameters
    ----------
    time : numpy.ndarray
        t_k [s], from 0.
    reference : numpy.ndarray
        xm [m]; NaN open loop.
    displacement : numpy.ndarray
        Measured, from the sensor's zero [m].
    command : numpy.ndarray
        u [V].
    load_force : numpy.ndarray
        F_L [N]; NaN where a bag does not say.
    state : dict of str to numpy.ndarray, optional
        controller_state's fields by name (STATE_FIELDS, SI units); {} open loop.
    held : numpy.ndarray or None, optional
        The command the plant held over the step after each sample [V] (a bag whose plant
        gives its effort); None: unknown.
    """

    time: np.ndarray
    reference: np.ndarray
    displacement: np.ndarray  # measured, from the sensor's zero [m]
    command: np.ndarray  # [V]
    load_force: np.ndarray  # [N]
    state: dict[str, np.ndarray] = field(default_factory=dict)
    # [V] the command the plant held over the step after each sample (a bag whose plant gives
    # its effort), to tell where a late command left the one before in force; None: unknown
    held: np.ndarray | None = None


COLUMNS = 3 + len(STATE_FIELDS)  # reference, measurement, command, controller_state


def sensor_noise(scenario: Scenario) -> np.ndarray:
    """The unit normal draws of the sensor noise, one a sample, as the plant node draws them
    (piezo_control.plant.stage.noise_source); zeros for a noiseless chain."""
    if not scenario.preset.chain.noisy:
        return np.zeros(scenario.samples)
    return _unit_draws(scenario.seed, scenario.samples).copy()


@lru_cache(maxsize=16)
def _unit_draws(seed: int, samples: int) -> np.ndarray:
    """The first ``samples`` draws of noise_source(seed), kept: a search runs many scenarios
    of one seed, and Python's draws cost more than the compiled loop."""
    draw = noise_source(seed)
    return np.array([draw() for _ in range(samples)])


@compiled
def closed_loop(
    model: np.ndarray, chain: ChainConstants, substeps: int, gains: ControlGains,
    carried: ControllerState, closed: bool, shape: WaveShape, loads: np.ndarray,
    noise: np.ndarray, period: float, out: np.ndarray, memory: np.ndarray,
) -> None:
    """Run out.shape[1] samples from rest into ``out`` (COLUMNS x samples): at each, the sensor
    reads the stage (``noise``: unit draws), the controller steps on the reference at t = k T
    (``closed``; open loop: the reference is the command [V]; ``memory``: the learning's), and
    the stage holds the command over the period under ``loads`` [N]."""
    state = rest_state(model, chain, 0.0)
    for k in range(out.shape[1]):
        measured = measurement(chain, state[0], noise[k])
        reference = ReferencePoint(*reference_point(shape, k * period))
        if closed:
            carried = controller_step(gains, carried, reference, measured, period, memory)
            u = carried.command
            out[0, k] = reference.position
            values = state_values(gains, carried)
            for j in range(len(values)):
                out[3 + j, k] = values[j]
        else:
            u = reference.position
            out[0, k] = math.nan
        out[1, k] = measured
        out[2, k] = u
        state = plant_step(model, chain, state, u, loads[k], period, substeps)


def simulate(scenario: Scenario) -> Run:
    """Run the scenario; open loop (no controller) holds the waveform's value as the command.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    Run
        One value a sample of ``scenario.samples``.
    """
    # open loop: the default controller's gains and state go in unread (the kernel's
    # arguments need their types all the same)
    controller = Controller(scenario.controller)
    controller.follow_reference(scenario.waveform)
    n, period, preset = scenario.samples, scenario.period, scenario.preset
    time = np.arange(n) * period  # t_k = k T, as the nodes stamp them
    loads = np.broadcast_to(load_at(scenario.load_steps, time), n).astype(float)
    out = np.zeros((COLUMNS, n))  # a row a signal: the Run's arrays without a copy
    closed = scenario.controller is not None
    closed_loop(preset.model_constants, preset.chain.constants, preset.substeps,
                controller.gains, controller.carried_state, closed, scenario.waveform.shape,
                loads, sensor_noise(scenario), period, out, controller.memory)
    state = dict(zip(STATE_FIELDS, out[3:])) if closed else {}
    return Run(time=time, reference=out[0], displacement=out[1], command=out[2],
               load_force=loads, state=state)


def open_loop_run(preset: Preset, commands: np.ndarray, period: float = 1e-3) -> Run:
    """The stage under a command [V] per sample, each held over [t_k, t_k+1), from rest: the
    record an open-loop excitation gives (what the plant node does under the excitation node).

    Parameters
    ----------
    preset : Preset
        The plant.
    commands : numpy.ndarray
        u_k [V].
    period : float, optional
        T [s]; 1 ms by default.

    Returns
    -------
    Run
        Without a reference (NaN) or controller state; each displacement measured at t_k,
        before u_k is applied.
    """
    from piezo_control.plant.stage import Stage

    stage = Stage(preset)
    measured = np.empty(commands.size)
    for k, command in enumerate(commands):
        measured[k] = stage.measure()
        stage.step(float(command), period)
    n = commands.size
    return Run(time=np.arange(n) * period, reference=np.full(n, np.nan), displacement=measured,
               command=np.asarray(commands, dtype=float), load_force=np.zeros(n))


@compiled_nogil
def closed_loops(
    params: np.ndarray, chain: ChainConstants, substeps: int, gains: ControlGains,
    carried: ControllerState, shape: WaveShape, loads: np.ndarray, noise: np.ndarray,
    period: float, out: np.ndarray, memory: np.ndarray, start: int, stop: int,
) -> None:
    """:func:`closed_loop` for the plants ``params[start:stop]`` (rows of
    piezo_control.plant.models.family.model_constants), each with ``loads[i]``, ``noise[i]`` and
    ``out[i]`` its own, and the learning's memory ``memory[i]`` (one shared when it is off: then
    only cleared)."""
    for i in range(start, stop):
        closed_loop(params[i], chain, substeps, gains, carried, True, shape,
                    loads[i], noise[i], period, out[i], memory[i % memory.shape[0]])


def simulate_batch(scenarios: Sequence[Scenario]) -> Run:
    """N closed loops (parameter sweeps, Monte Carlo robustness), each one the scalar loop.

    The scenarios may differ in their plant physics (``preset.model``: mass, K_E, friction,
    stiffness, ...), their load steps and their seeds; all else must be equal. Returns a Run
    whose columns are (samples, N) arrays (``time`` stays (samples,)): column i equals
    ``simulate(scenarios[i])``, sensor noise included.

    Parameters
    ----------
    scenarios : sequence of Scenario
        Closed loops, at least one.

    Returns
    -------
    Run
        Its signals and state fields (samples, N).

    Raises
    ------
    ValueError
        An open-loop scenario, or scenarios that differ in more than preset.model,
        load_steps and seed.
    """
    first = scenarios[0]
    if first.controller is None:
        raise ValueError("simulate_batch runs closed loops: the scenarios need a controller")
    for other in scenarios[1:]:
        same_preset = replace(other.preset, model=first.preset.model) == first.preset
        if not same_preset or replace(other, preset=first.preset, load_steps=first.load_steps,
                                      seed=first.seed) != first:
            raise ValueError("batch scenarios may differ only in preset.model, load_steps"
                             " and seed")
    n, period, preset = first.samples, first.period, first.preset
    controller = Controller(first.controller)
    controller.follow_reference(first.waveform)
    learning = controller.gains.learning.on
    memory = np.zeros((len(scenarios) if learning else 1, *controller.memory.shape))
    time = np.arange(n) * period
    loads = np.stack([np.broadcast_to(load_at(s.load_steps, time), n)
                      for s in scenarios]).astype(float)
    noise = np.stack([sensor_noise(s) for s in scenarios])
    params = np.array([s.preset.model_constants for s in scenarios])
    out = np.empty((len(scenarios), COLUMNS, n))

    def run(start: int, stop: int) -> None:
        closed_loops(params, preset.chain.constants, preset.substeps, controller.gains,
                     controller.carried_state, first.waveform.shape, loads, noise, period, out,
                     memory, start, stop)

    # one share of the loops a core: the kernel releases the GIL
    bounds = np.linspace(0, len(scenarios), min(os.cpu_count() or 1, len(scenarios)) + 1)
    shares = [(int(a), int(b)) for a, b in zip(bounds[:-1], bounds[1:])]
    with ThreadPoolExecutor(len(shares)) as pool:
        for done in [pool.submit(run, a, b) for a, b in shares]:
            done.result()
    columns = out.transpose(1, 2, 0)  # (COLUMNS, samples, N) views of the loops' rows
    return Run(time=time, reference=columns[0], displacement=columns[1], command=columns[2],
               load_force=loads.T, state=dict(zip(STATE_FIELDS, columns[3:])))
