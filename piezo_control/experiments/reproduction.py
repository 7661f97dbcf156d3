"""The reproduction of the paper's experiments (Figs. 2, 5, 7-10), without ROS: the cases, their
scenarios, the controller parameters of each configuration, the run of every case (its
``record`` step given: offline here, through the nodes in piezo_control.ros.reproduction), the
analysis of each bag and the summary (`piezo reproduce` writes it as summary.json).

Steps: (1) record an open-loop excitation of the px300 stage and identify eq. (10) from it,
(2) run each case (Figs. 2 and 5 open loop; Figs. 7-10 closed loop, with a PI twin of every
adaptive sine) under three controller configurations: "tuned" (config/px300_reproduction.yaml
plus the identified estimates), "interpreted" (the printed gains read in the paper's signal
domain, see INTERPRETED) and "printed" (the paper's numbers taken literally in SI units),
(3) analyse every bag.
"""

from __future__ import annotations

import json
import math
import multiprocessing
import shutil
from collections.abc import Callable, Iterator
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.analysis.identify import Identification, fit, write_parameter_file
from piezo_control.analysis.metrics import recovery_time
from piezo_control.analysis.run_report import Analysed, analyse
from piezo_control.analysis.simulation import Run, Scenario, open_loop_run, simulate
from piezo_control.bags.runs import read_run, write_run
from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PX300_AMPLIFIER_GAIN, PX300_SENSOR_GAIN, Preset, get_preset
from piezo_control.references.excitation import dynamics_command
from piezo_control.references.waveforms import Waveform

UM = 1e-6
LOAD_FORCE = -10.0  # [N], pushes the mover forward: the 0-50 um square stays within the
#                     amplifier's range at its top level (see docs/reproduction.md)
# Section IV-B, taken literally in SI units; the paper gives no initial estimates, no leakage
# and no velocity filter (the package's default corner, tuned for neither reading).
PRINTED = {
    "kp": 1.5, "ki": 25.0, "k1": 11.0, "k2": 110.0, "beta_k": 11.0, "beta_0": 1e5,
    "beta_1": 1e-3, "beta_2": 1e-3, "beta_3": 1e-3, "regressor": "measured", "sgn_width": 0.0,
    "leakage": 0.0, "velocity_cutoff": CONTROLLER_PARAMS["velocity_cutoff"].default,
    "theta0_initial": 0.0, "theta1_initial": 0.0, "theta2_initial": 0.0, "theta3_initial": 0.0,
}
# The printed gains under the reading that makes them behave as the paper says: PI error in
# sensor volts, output in actuator volts; the adaptive law with its printed gains, seeded with
# the identified estimates and built on the desired-compensation regressor.
INTERPRETED = {
    **PRINTED,
    "kp": 1.5 * PX300_SENSOR_GAIN / PX300_AMPLIFIER_GAIN,
    "ki": 25.0 * PX300_SENSOR_GAIN / PX300_AMPLIFIER_GAIN,
    "regressor": "desired",
}
CONFIGURATIONS = ("tuned", "interpreted", "printed")
FIGURES = ("2", "5", "7", "8", "9", "10")


@dataclass(frozen=True)
class Case:
    """One experiment: a figure's reference under one controller and configuration."""

    figure: str  # one of FIGURES
    controller: str  # "pi", "adaptive" or "open_loop"
    configuration: str  # one of CONFIGURATIONS, or "-" (open loop)
    preset: str
    waveform: Waveform  # metres, or volts for an open loop
    periods: int = 3
    load_steps: tuple[tuple[float, float], ...] = ()

    @property
    def duration(self) -> float:
        return self.periods / self.waveform.frequency

    @property
    def name(self) -> str:
        w = self.waveform
        unit, scale = ("V", 1.0) if self.controller == "open_loop" else ("um", 1e6)
        span = f"{scale * (w.offset - w.amplitude):g}to{scale * (w.offset + w.amplitude):g}{unit}"
        load = "_load" if self.load_steps else ""
        return (f"fig{self.figure}_{self.controller}_{self.configuration}_{w.kind}_{span}_"
                f"{w.frequency:g}Hz{load}").replace("-", "m").replace("_m_", "_")

    @property
    def load_force(self) -> float:
        return self.load_steps[-1][1] if self.load_steps else 0.0


def square(span: float, frequency: float) -> Waveform:
    """The paper's square 0..span.

    Parameters
    ----------
    span : float
        Its high level [m] (the low one is 0).
    frequency : float
        [Hz].

    Returns
    -------
    Waveform
        A square of amplitude and offset span / 2.
    """
    return Waveform("square", span / 2, span / 2, frequency)


def cases(configurations: tuple[str, ...] = CONFIGURATIONS) -> list[Case]:
    """Every case: the open loops once, the closed loops once per configuration.

    Parameters
    ----------
    configurations : tuple of str
        Some of CONFIGURATIONS (default all).

    Returns
    -------
    list of Case
        Figs. 2 and 5 open loop, then for each configuration Figs. 7-10's cases, PI and
        adaptive.
    """
    out = [Case("2", "open_loop", "-", "paper", Waveform("sine", 5.0, 0.0, 1.0), periods=2),
           Case("5", "open_loop", "-", "px300", Waveform("sine", 7.5, 0.0, 1.0), periods=2)]
    for config in configurations:
        for span in (50 * UM, 10 * UM):
            for frequency in (0.5, 1.0):
                out += [Case("7", "pi", config, "px300", square(span, frequency)),
                        Case("8", "adaptive", config, "px300", square(span, frequency))]
        for amplitude in (50 * UM, 10 * UM):
            for frequency in (0.5, 1.0):
                sine = Waveform("sine", amplitude, 0.0, frequency)
                out += [Case("9", "adaptive", config, "px300", sine),
                        Case("9", "pi", config, "px300", sine)]
        # The load comes on halfway through the second high level and stays.
        load = ((3.5, LOAD_FORCE),)
        out += [Case("10", mode, config, "px300", square(50 * UM, 0.5), load_steps=load)
                for mode in ("pi", "adaptive")]
    return out


def controller_parameters(case: Case, identified: Identification) -> dict[str, object]:
    """The controller parameters of a case under its configuration.

    Parameters
    ----------
    case : Case
        A closed-loop case.
    identified : Identification
        Eq. (10)'s estimates: the adaptive law's initial ones ("tuned"; "printed": KE only).

    Returns
    -------
    dict of str to object
        config/px300_reproduction.yaml's controller parameters under the configuration's
        changes (PRINTED, INTERPRETED), with the case's mode.
    """
    cfg = config_parameters("px300_reproduction.yaml", "controller")
    cfg.update(identified.parameters())
    if case.configuration == "printed":
        cfg.update(PRINTED, ke_initial=identified.ke)  # KE_hat must start somewhere: eq. (15)
    elif case.configuration == "interpreted":
        cfg.update({k: v for k, v in INTERPRETED.items() if not k.endswith("_initial")})
    cfg["mode"] = case.controller
    return cfg


def scenario(case: Case, identified: Identification | None) -> Scenario:
    """The offline loop of a case.

    Parameters
    ----------
    case : Case
        Any case.
    identified : Identification or None
        Eq. (10)'s estimates, for a closed loop (:func:`controller_parameters`); None for an
        open loop.

    Returns
    -------
    Scenario
        The case's stage, controller (None: open loop), reference, duration and load steps.
    """
    preset: Preset = get_preset(case.preset)
    controller = None if case.controller == "open_loop" else controller_parameters(case, identified)
    return Scenario(preset, controller, case.waveform, case.duration,
                    load_steps=case.load_steps)


def identification_run(duration: float = 6.0) -> Run:
    """The identification program's dynamics section (references.excitation) on the px300
    stage, open loop: eq. (10) is what the paper's controller needs.

    Parameters
    ----------
    duration : float
        [s] of the program.

    Returns
    -------
    Run
        The open-loop run, sampled at 1 ms.
    """
    t = np.arange(round(duration / 1e-3)) * 1e-3
    return open_loop_run(get_preset("px300"), dynamics_command(t, duration=duration))


@dataclass
class Outcome:
    """A recorded case's bag and analysis; ``extra``: the load step's figures (Fig. 10).
    ``failure``: why a case could not be recorded (then no analysis), else None."""

    case: Case
    bag: Path
    analysed: Analysed | None
    extra: dict[str, float] = field(default_factory=dict)
    failure: str | None = None


def load_recovery(case: Case, run: Run) -> dict[str, float]:
    """Fig. 10: time until the error is back within 2 % of the span after the load step.

    Parameters
    ----------
    case : Case
        The case run.
    run : Run
        Its run.

    Returns
    -------
    dict of str to float
        "load_recovery_time" [s] (NaN: not within the level) and "load_peak_error" [m] over
        the level the load comes on in; empty without a load step.
    """
    if not case.load_steps:
        return {}
    start = case.load_steps[-1][0]
    half = 0.5 / case.waveform.frequency
    level_end = (math.floor(start / half) + 1) * half  # the next edge
    span = 2 * case.waveform.amplitude
    error = run.reference - run.displacement
    return {"load_recovery_time": recovery_time(run.time, error, start, level_end, 0.02 * span),
            "load_peak_error": float(np.max(np.abs(error[(run.time >= start)
                                                          & (run.time < level_end)])))}


Job = tuple[Case, Scenario, Path]  # a case, its scenario and the bag to record it in


@dataclass(frozen=True)
class Failed:
    """What a ``record`` step yields for a job it could not record (after its retry)."""

    job: Job
    reason: str


def run_offline(case: Case, scene: Scenario, bag: Path) -> None:
    """A job's scenario simulated in the core and written to its bag.

    Parameters
    ----------
    case : Case
        The job's case (a job is unpacked whole; the scenario holds what is simulated).
    scene : Scenario
        What to simulate.
    bag : Path
        Where to write the run.
    """
    write_run(simulate(scene), bag)


def record_offline(jobs: list[Job]) -> Iterator[Job]:
    """Every job in the core, in order: the ``record`` step of :func:`reproduce` offline.

    Parameters
    ----------
    jobs : list of Job
        (case, scenario, bag) triples.

    Yields
    ------
    Job
        Each job, once its bag is written.
    """
    for job in jobs:
        run_offline(*job)
        yield job


def analyse_case(case: Case, bag: Path) -> Outcome:
    """A recorded case's metrics, from its bag (in a worker process, beside the next run).

    Parameters
    ----------
    case : Case
        The case.
    bag : Path
        Its bag.

    Returns
    -------
    Outcome
        The case, its bag, its analysis (after the first reference period; closed loops with
        the +/-7.5 V limits) and Fig. 10's load figures.
    """
    run = read_run(bag)
    limits = None if case.controller == "open_loop" else (-7.5, 7.5)
    analysed = analyse(case.name, run, 1.0 / case.waveform.frequency, limits)
    return Outcome(case, bag, analysed, load_recovery(case, run))


def reproduce(out: Path, record: Callable[[list[Job]], Iterator[Job | Failed]],
              configurations: tuple[str, ...], figures: tuple[str, ...] | None = None,
              progress: Callable[[int, int, str], None] | None = None) -> list[Outcome]:
    """Identify, record every case with ``record``, and analyse each bag as it comes.

    A job ``record`` yields as Failed is an Outcome with its failure: the other cases go on.

    Parameters
    ----------
    out : Path
        Where to write bags/ (emptied first), identified.yaml and identification.json.
    record : callable
        Records the jobs it is given, yielding each job once its bag is written, or a Failed
        (:func:`record_offline`, or the node runner's).
    configurations : tuple of str
        Some of CONFIGURATIONS.
    figures : tuple of str, optional
        Only these figures' cases (default all).
    progress : callable, optional
        ``progress(done, total, case name)`` after each recorded case.

    Returns
    -------
    list of Outcome
        The outcomes, in case order.
    """
    bags = out / "bags"
    if bags.exists():
        shutil.rmtree(bags)
    bags.mkdir(parents=True)
    write_run(identification_run(), bags / "identification")
    ident_run = read_run(bags / "identification")
    identified = fit(ident_run.time, ident_run.displacement, ident_run.command)
    write_parameter_file(identified, out / "identified.yaml")
    todo = [c for c in cases(configurations) if figures is None or c.figure in figures]
    # Spawned, not forked: this process may run DDS threads (the node runner's client).
    with ProcessPoolExecutor(1, mp_context=multiprocessing.get_context("spawn")) as analyst:
        analyses: dict[str, Any] = {}
        jobs = [(case, scenario(case, identified), bags / case.name) for case in todo]
        for done in record(jobs):
            if isinstance(done, Failed):
                case, _, bag = done.job
                analyses[case.name] = Outcome(case, bag, None, failure=done.reason)
            else:
                case, _, bag = done
                analyses[case.name] = analyst.submit(analyse_case, case, bag)
            if progress is not None:
                progress(len(analyses), len(todo), case.name)
        outcomes = [a if isinstance(a, Outcome) else a.result()
                    for a in (analyses[case.name] for case in todo)]
    (out / "identification.json").write_text(json.dumps(vars(identified), indent=2))
    return outcomes


def summary(outcomes: list[Outcome], out: Path) -> list[dict[str, object]]:
    """summary.json's entries.

    Parameters
    ----------
    outcomes : list of Outcome
        What :func:`reproduce` returned.
    out : Path
        The directory the bags' paths are given relative to.

    Returns
    -------
    list of dict
        Per case: its figure, controller, configuration, preset, reference, load, bag, its
        metrics, and "failed" with the reason if it could not be recorded.
    """
    entries = []
    for o in outcomes:
        w = o.case.waveform
        metrics = ({} if o.analysed is None or o.analysed.metrics is None
                   else o.analysed.metrics.as_dict())
        entries.append({
            "figure": o.case.figure, "controller": o.case.controller,
            "configuration": o.case.configuration, "preset": o.case.preset,
            "waveform": w.kind, "amplitude": w.amplitude, "offset": w.offset,
            "frequency": w.frequency, "load_force": o.case.load_force,
            "bag": str(o.bag.relative_to(out)), "metrics": {**metrics, **o.extra},
            **({} if o.failure is None else {"failed": o.failure}),
        })
    return entries
