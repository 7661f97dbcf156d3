"""A Scenario through the real nodes: plant, reference_generator, controller and recorder in four
processes over DDS, recorded as a bag and read back as a Run.

In lockstep (plant ``clock_mode: lockstep``, the others ``use_sim_time: true``; see
piezo_control.ros_lockstep) the run equals ``simulation.simulate(scenario)`` and repeats exactly, as
fast as the loop allows. ``lockstep=False`` runs it on the wall clock instead, as deployed.

Scenario -> parameters: ``preset`` -> plant ``preset``, ``signal_chain``, ``sensor_noise``;
``period`` -> plant and reference ``rate``, controller ``period``; ``seed`` -> plant ``seed``;
``load_steps`` -> plant ``load_schedule`` (applied on the plant's sample time);
``controller`` -> the controller's parameters; ``waveform`` -> the reference's ``waveform``,
``amplitude``, ``offset``, ``frequency``, ``edge_time``; ``duration`` -> plant
``lockstep_duration`` (in real time: how long the loop runs).
"""

from __future__ import annotations

import re
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from piezo_control.processes import running
from piezo_control.run_bag import read_run
from piezo_control.simulation import Run, Scenario, load_at

STARTUP_TIMEOUT = 60.0  # [s] process start, imports and discovery on a loaded 2-core machine
SUMMARY = re.compile(r"lockstep: (\d+) samples, (\d+) timeouts, ([\d.]+) s")
REALTIME_STARTUP = 5.0  # [s] of wall clock before a real-time run's samples count
RECORDER_GRACE = 0.5  # [s] for the recorder to take the last messages before it is stopped


def plant_parameters(scenario: Scenario) -> dict[str, Any]:
    """The plant parameters that rebuild ``scenario.preset``; ValueError if none do."""
    from piezo_control.nodes.plant import build_preset

    preset = scenario.preset
    sensor = preset.chain.sensor
    values: dict[str, Any] = {"preset": preset.name, "signal_chain": sensor is not None,
                              "sensor_noise": sensor.noise_std if sensor is not None else 0.0}
    if build_preset(values) != preset:
        raise ValueError(f"preset {preset.name!r} is changed in ways plant parameters cannot"
                         " express (only signal_chain and sensor_noise)")
    return {**values, "rate": 1.0 / scenario.period, "seed": scenario.seed,
            "load_schedule": " ".join(f"{t!r}:{f!r}" for t, f in scenario.load_steps)}


def node_parameters(scenario: Scenario, lockstep: bool) -> dict[str, dict[str, Any]]:
    if scenario.controller is None:
        raise ValueError("run_nodes runs closed loops: the scenario needs a controller")
    wave = scenario.waveform
    plant = plant_parameters(scenario)
    if lockstep:
        plant.update(clock_mode="lockstep", lockstep_duration=scenario.duration,
                     lockstep_subscribers=2)  # the controller and the recorder
    sim_time = {"use_sim_time": lockstep}
    return {
        "plant": plant,
        "controller": {**dict(scenario.controller), "period": scenario.period, **sim_time},
        "reference_generator": {"waveform": wave.kind, "amplitude": wave.amplitude,
                                "offset": wave.offset, "frequency": wave.frequency,
                                "edge_time": wave.edge_time, "rate": 1.0 / scenario.period,
                                **sim_time},
    }


def run_nodes(scenario: Scenario, bag_dir: Path | None = None, lockstep: bool = True,
              log_dir: Path | None = None) -> Run:
    """Run ``scenario`` through the nodes, record ``bag_dir`` (default: under ``log_dir``), and
    return its Run (``load_force`` from the scenario's schedule). Lockstep raises RuntimeError
    if the plant reports a timeout or the bag lacks samples: such a run is not the scenario."""
    log_dir = Path(log_dir or tempfile.mkdtemp(prefix="piezo_run_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    bag_dir = Path(bag_dir or log_dir / "bag")
    params = node_parameters(scenario, lockstep)
    params_file = log_dir / "run_parameters.yaml"
    params_file.write_text(yaml.safe_dump(
        {f"/**/{name}": {"ros__parameters": values} for name, values in params.items()}))
    common = ["--params-file", str(params_file)]
    # The recorder stays on the wall clock: its discovery timers must run before sim time does.
    first = [("recorder", ["-p", f"output:={bag_dir}"]),
             ("controller", common), ("reference_generator", common)]
    from piezo_control.processes import start_node, stop
    from piezo_control.ros_client import RosClient

    with running(first, log_dir=log_dir) as processes:
        client = RosClient("piezo_run")
        try:
            # The reference link and the recorder's subscriptions are in place before the
            # plant's first sample; the plant itself waits for its own links.
            if not client.spin_until(lambda: client.node.count_subscribers("/reference") >= 2
                                     and client.node.count_subscribers("/displacement") >= 1,
                                     STARTUP_TIMEOUT):
                raise RuntimeError(f"nodes did not come up in {STARTUP_TIMEOUT} s; see {log_dir}")
        finally:
            client.close()
        plant_log = log_dir / "3_plant.log"
        plant = start_node("plant", common, log=plant_log)
        try:
            if lockstep:  # the plant exits by itself after its last sample
                plant.wait(STARTUP_TIMEOUT + 100.0 * scenario.duration)
            else:
                time.sleep(REALTIME_STARTUP + scenario.duration)
        finally:
            stop(plant)
        time.sleep(RECORDER_GRACE)
        stop(processes[0])  # the recorder closes its bag on SIGINT
    run = read_run(bag_dir)
    if lockstep:
        check_lockstep(run, scenario, plant_log.read_text())
    run.load_force = load_at(scenario.load_steps, run.time, np) + 0.0 * run.time
    return run


def check_lockstep(run: Run, scenario: Scenario, plant_log: str) -> None:
    summary = SUMMARY.search(plant_log)
    if summary is None:
        raise RuntimeError(f"the plant printed no lockstep summary:\n{plant_log}")
    timeouts = int(summary.group(2))
    if timeouts or run.time.size != scenario.samples:
        raise RuntimeError(f"lockstep run broken: {timeouts} timeouts, {run.time.size} of"
                           f" {scenario.samples} samples recorded")
