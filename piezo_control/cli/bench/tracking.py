"""`piezo bench tracking`: the tracking table of docs/control.md in real time, beside the
offline core.

The three nodes run at normal priority with config/px300_demo.yaml (the best controller:
adaptive + feedforward + learning), in three processes and then composed in one process
(`loop`); an outside subscriber reads controller_state.
For each reference of piezo_control.experiments.beyond it measures the RMS error after
``--duration`` (default 12 s) of learning, then with the learning off (the feedforward on).
It then measures a change of frequency (+/-50 um sine, 1 -> 2 Hz, FREQUENCY_CHANGE_DELAY after
it) and the closed loop's response to a sweep (-3 dB bandwidth, peak sensitivity). Each row
has the offline core's figure for the same case beside it, and the plant's stale and forecast
steps (eq. (P1)) over the window from its /diagnostics.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from piezo_control.analysis.frequency_response import closed_loop_response
from piezo_control.analysis.metrics import max_abs, rms
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.cli.bench.common import PERIOD, finish
from piezo_control.cli.controller_state import ControllerStateLog
from piezo_control.experiments.beyond import PI_NOTCH, REFERENCES, TARGETS, layer_parameters
from piezo_control.params.files import config_file, config_parameters
from piezo_control.params.interface import DIAGNOSTICS
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

if TYPE_CHECKING:
    from piezo_control.ros.client import RosClient

WINDOW = 3.0  # [s] of whole periods for each figure (at most --duration, for short runs)
# [s] from switching the learning off to its figure, and from the change of frequency to its
# figure (each at most --duration, for short runs)
LEARNING_OFF_SETTLE = 2.0
FREQUENCY_CHANGE_DELAY = 3.0
BEST = "adaptive + feedforward + learning"
NO_LEARNING = "adaptive + feedforward"
# A log chirp of 10 um, 1-300 Hz (its fade 0.1 s), and the seconds of one sweep: as long as
# it is recorded (10 s, at most --duration).
SWEEP = ("sweep", 10e-6, 0.0, 1.0, 0.1, 300.0, 10.0)
BANDWIDTH_CASES = ("pi", PI_NOTCH, NO_LEARNING)  # layers of piezo_control.experiments.beyond


class StateLog:
    """reference, displacement and error of every controller_state received, with stamps, and
    the plant's stale and forecast steps from its /diagnostics (reported once a second, so
    counted over the window give or take a second)."""

    FIELDS = ("reference", "displacement", "error")
    COUNTS = {"stale": "stale_steps", "forecast_steps": "forecast_steps"}

    def __init__(self, client: RosClient) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.states = ControllerStateLog(client, self.FIELDS)
        self.counts: dict[str, int] = {}
        self.counts_at_clear: dict[str, int] = {}
        client.node.create_subscription(DiagnosticArray, DIAGNOSTICS, self._on_diagnostics, 10)

    def _on_diagnostics(self, message) -> None:  # message: a DiagnosticArray
        for status in message.status:
            if status.name == "/plant":
                values = {item.key: item.value for item in status.values}
                self.counts = {key: int(values[key]) for key in self.COUNTS if key in values}

    def clear(self) -> None:
        self.states.clear()
        self.counts_at_clear = dict(self.counts)

    def take(self) -> dict[str, np.ndarray]:
        """The samples since the last take or clear: stamp [s] and FIELDS [m]; and the plant's
        steps counted since (COUNTS' names), if it reported."""
        counted = {name: np.array(self.counts[key] - self.counts_at_clear[key])
                   for key, name in self.COUNTS.items()
                   if key in self.counts and key in self.counts_at_clear}
        self.counts_at_clear = dict(self.counts)
        return {**self.states.take(), **counted}


def wave_parameters(wave: Waveform) -> dict[str, object]:
    return {"waveform": wave.kind, "amplitude": wave.amplitude, "offset": wave.offset,
            "frequency": wave.frequency, "edge_time": wave.edge_time,
            "frequency_end": wave.frequency_end or 100.0}


def measured(log: StateLog, client: RosClient, seconds: float) -> dict[str, np.ndarray]:
    log.clear()
    client.spin_for(seconds)
    return log.take()


def figures(record: dict[str, np.ndarray]) -> dict[str, float]:
    error, stamps = record["error"], record["stamp"]
    expected = 1 + round((stamps[-1] - stamps[0]) / PERIOD) if stamps.size else 0
    return {"rms_nm": rms(error) * 1e9, "max_nm": max_abs(error) * 1e9,
            "received_%": 100.0 * stamps.size / max(expected, 1),
            **{name: int(record[name]) for name in StateLog.COUNTS.values() if name in record}}


def window(learning: float) -> float:
    """The seconds each figure is taken over."""
    return min(WINDOW, learning)


def offline_rms(controller: dict, wave: Waveform, duration: float, seconds: float) -> float:
    """RMS error [m] over the last ``seconds`` of an offline run from rest (the node's run
    comes from the case before it)."""
    run = simulate(Scenario(PX300, controller, wave, duration))
    return rms((run.reference - run.displacement)[-round(seconds / PERIOD):])


COMPOSITIONS = {  # how the three nodes run (`--nodes`): the executables started
    "processes": ("plant", "reference_generator", "controller"),
    "composed": ("loop",),
}


def run(args: argparse.Namespace) -> int:
    learning = args.duration
    demo = config_parameters("px300_demo.yaml", "controller")
    offline = {  # the offline core's figure of each case, from rest
        (name, layer): 1e9 * offline_rms({**demo, **layer_parameters(layer)}, wave,
                                         seconds + window(learning), window(learning))
        for name, wave in REFERENCES.items()
        for layer, seconds in ((BEST, learning),
                               (NO_LEARNING, min(LEARNING_OFF_SETTLE, learning)))}
    rows: list[dict[str, object]] = []
    for nodes in args.nodes or COMPOSITIONS:
        measured_rows = measure(nodes, COMPOSITIONS[nodes], learning, demo)
        if measured_rows is None:
            return 1
        for row in measured_rows:
            key = (row["reference"], row["controller"])
            rows.append({"nodes": nodes, **row,
                         **({"offline_nm": offline[key]} if key in offline else {})})
    return finish("tracking", rows, args.json, learning_time_s=learning,
                  window_s=window(learning), config="config/px300_demo.yaml", priority="normal")


def measure(nodes: str, executables: tuple[str, ...], learning: float,
            demo: dict) -> list[dict[str, object]] | None:
    """Every case on the running nodes, in turn; None if the loop never closed."""
    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import running

    ros_args = ["--params-file", str(config_file("px300_demo.yaml"))]
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_tracking_"))
    print(f"{nodes}, normal priority, {config_file('px300_demo.yaml')}; logs {log_dir}")
    rows: list[dict[str, object]] = []
    with running([(name, ros_args) for name in executables],
                 {**os.environ, "PIEZO_REALTIME": "0"}, log_dir):
        client = RosClient("piezo_bench_tracking")
        try:
            log = StateLog(client)
            if not client.spin_until(lambda: len(log.states.messages) > 100, 30.0):
                print(f"no controller_state after 30 s; see {log_dir}")
                return None
            client.spin_for(2.0)
            for (name, wave), target in zip(REFERENCES.items(), TARGETS):
                print(f"{name}: {learning:g} s of learning ...", flush=True)
                client.set_or_raise("/controller", layer_parameters(BEST), atomically=True)
                client.set_or_raise("/reference_generator", wave_parameters(wave))
                client.spin_for(learning)
                rows.append({"reference": name, "controller": BEST, "target_nm": target * 1e9,
                             **figures(measured(log, client, window(learning)))})
                client.set_or_raise("/controller", layer_parameters(NO_LEARNING),
                                    atomically=True)
                client.spin_for(min(LEARNING_OFF_SETTLE, learning))
                rows.append({"reference": name, "controller": NO_LEARNING,
                             **figures(measured(log, client, window(learning)))})
            rows.append(frequency_change(client, log, learning))
            rows.extend(bandwidths(client, log, demo, min(SWEEP[-1], max(learning, 1.0))))
        finally:
            client.close()
    return rows


def frequency_change(client: RosClient, log: StateLog, learning: float) -> dict[str, object]:
    """The +/-50 um sine learned at 1 Hz, then 2 Hz: the error FREQUENCY_CHANGE_DELAY after."""
    sine = REFERENCES["sine +/-50 um 1 Hz"]
    print("frequency change 1 -> 2 Hz ...", flush=True)
    client.set_or_raise("/controller", layer_parameters(BEST), atomically=True)
    client.set_or_raise("/reference_generator", wave_parameters(sine))
    client.spin_for(learning)
    log.clear()
    started = time.monotonic()
    client.set_or_raise("/reference_generator", {"frequency": 2.0})
    delay = min(FREQUENCY_CHANGE_DELAY, learning)
    client.spin_for(delay - (time.monotonic() - started))
    during = log.take()
    after = measured(log, client, window(learning))
    return {"reference": f"sine +/-50 um, 1 -> 2 Hz, {delay:g} s after", "controller": BEST,
            "target_nm": 1000.0, **figures(after),
            "max_since_change_nm": 1e9 * max_abs(during["error"])}


def bandwidths(client: RosClient, log: StateLog, demo: dict,
               seconds: float) -> list[dict[str, object]]:
    """The closed loop's response to a SWEEP of ``seconds``, learning off, for PI (the demo's
    gains, and three times them behind a notch) and the adaptive law with the feedforward."""
    sweep = Waveform(*SWEEP[:-1], seconds)
    rows = []
    client.set_or_raise("/reference_generator", {**wave_parameters(sweep),
                                                 "sweep_time": seconds})
    for layer in BANDWIDTH_CASES:
        print(f"sweep 1-300 Hz, {layer} ...", flush=True)
        client.set_or_raise("/controller", layer_parameters(layer), atomically=True)
        client.spin_for(1.0)
        record = measured(log, client, seconds)
        resolution = max(1.0, 2.0 / seconds)  # [Hz] at least two segments in the record
        response = closed_loop_response(record["reference"], record["displacement"], PERIOD,
                                        resolution)
        offline = simulate(Scenario(PX300, {**demo, **layer_parameters(layer)}, sweep,
                                    seconds + 1.0))
        skip = round(1.0 / PERIOD)
        core = closed_loop_response(offline.reference[skip:], offline.displacement[skip:],
                                    PERIOD, resolution)
        rows.append({"reference": f"sweep {sweep.amplitude * 1e6:g} um 1-300 Hz",
                     "controller": layer, "bandwidth_hz": response.bandwidth,
                     "peak_sensitivity_db": response.peak_sensitivity,
                     "offline_bandwidth_hz": core.bandwidth,
                     "offline_peak_sensitivity_db": core.peak_sensitivity})
    return rows
