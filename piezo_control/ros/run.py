"""A Scenario through the real nodes: plant, reference_generator, controller and recorder in four
processes over DDS, recorded as a bag and read back as a Run.

In lockstep (plant ``clock_mode: lockstep``, the others ``use_sim_time: true``; see
piezo_control.ros.lockstep) the run equals ``simulation.simulate(scenario)`` and repeats exactly, as
fast as the loop allows. ``lockstep=False`` runs it on the wall clock instead, as deployed.

Scenario -> parameters: ``preset`` -> plant ``preset``, ``signal_chain``, ``sensor_noise``;
``period`` -> plant and reference ``rate``, controller ``period``; ``seed`` -> plant ``seed``;
``load_steps`` -> plant ``load_schedule`` (applied on the plant's sample time);
``controller`` -> the controller's parameters; ``waveform`` -> the reference's ``waveform``,
``amplitude``, ``offset``, ``frequency``, ``edge_time``; ``duration`` -> plant
``lockstep_duration`` (in real time: how long the loop runs). A lockstep run is one run of a
piezo_control.ros.session.LockstepSession; for many runs, use one session.
"""

from __future__ import annotations

import tempfile
import time
from pathlib import Path
from typing import Any

from piezo_control.analysis.simulation import Run, Scenario
from piezo_control.bags.runs import read_run
from piezo_control.plant.load_schedule import load_at
from piezo_control.ros.client import RosClient
from piezo_control.ros.processes import running, start_node, stop, write_params_file
from piezo_control.ros.session import (
    LockstepSession,
    controller_parameters,
    plant_parameters,
    reference_parameters,
)

STARTUP_TIMEOUT = 60.0  # [s] process start, imports and discovery on a loaded 2-core machine
REALTIME_STARTUP = 5.0  # [s] of wall clock before a real-time run's samples count
RECORDER_GRACE = 0.5  # [s] for the recorder to take the last messages before it is stopped


def realtime_parameters(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """The launch parameters of a real-time run of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to dict
        Each node's parameters by node name (plant, controller, reference_generator).
    """
    return {
        "plant": plant_parameters(scenario),
        "controller": controller_parameters(scenario),
        "reference_generator": {**reference_parameters(scenario), "rate": 1.0 / scenario.period},
    }


def run_nodes(scenario: Scenario, bag_dir: Path | None = None, lockstep: bool = True,
              log_dir: Path | None = None) -> Run:
    """Run ``scenario`` through the nodes, recorded as a bag, and read it back.

    Parameters
    ----------
    scenario : Scenario
        The run.
    bag_dir : Path, optional
        The bag; None: ``bag`` under ``log_dir``.
    lockstep : bool, optional
        In lockstep (equal to the offline run); False: on the wall clock, as deployed.
    log_dir : Path, optional
        The nodes' logs; None: a new temporary directory.

    Returns
    -------
    Run
        The recorded run, ``load_force`` from the scenario's schedule.

    Raises
    ------
    RuntimeError
        The nodes did not come up; in lockstep also a timeout or samples missing from the
        bag: such a run is not the scenario.
    """
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="piezo_run_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = Path(bag_dir or log_dir / "bag")
    if lockstep:
        with LockstepSession(scenario, log_dir) as session:
            return session.run(scenario, bag_dir)
    params_file = write_params_file(log_dir / "run_parameters.yaml",
                                    realtime_parameters(scenario))
    common = ["--params-file", str(params_file)]
    first = [("recorder", ["-p", f"output:={bag_dir}"]),
             ("controller", common), ("reference_generator", common)]
    with running(first, log_dir=log_dir) as processes:
        client = RosClient("piezo_run")
        try:
            # The reference link and the recorder's subscriptions are in place before the
            # plant's first sample.
            if not client.spin_until(lambda: client.node.count_subscribers("/reference") >= 2
                                     and client.node.count_subscribers("/displacement") >= 1,
                                     STARTUP_TIMEOUT):
                raise RuntimeError(f"nodes did not come up in {STARTUP_TIMEOUT} s; see {log_dir}")
        finally:
            client.close()
        plant = start_node("plant", common, log=log_dir / "3_plant.log")
        try:
            time.sleep(REALTIME_STARTUP + scenario.duration)
        finally:
            stop(plant)
        time.sleep(RECORDER_GRACE)
        stop(processes[0])  # the recorder closes its bag on SIGINT
    run = read_run(bag_dir)
    run.load_force = load_at(scenario.load_steps, run.time) + 0.0 * run.time
    return run
