"""`piezo bench control`: the tracking table of issue 13, offline: RMS error of each controller
layer (PI, adaptive, each with the hysteresis feedforward and the learning) on each reference,
for every stage model of piezo_sim.presets and the px300's perturbations, one configuration
(config/px300_demo.yaml) for all of them. Each run is the offline core (the nodes' code),
the error taken over the last second, after the learning has had the rest."""

from __future__ import annotations

import argparse

import numpy as np

from piezo_control.cli.bench.common import finish
from piezo_control.core.config_files import config_parameters
from piezo_control.core.simulation import Scenario, simulate
from piezo_control.core.waveforms import Waveform
from piezo_sim.presets import PERTURBATIONS, PRESETS, get_preset

REFERENCES = {
    "sine +/-50 um 1 Hz": Waveform("sine", 50e-6, 0.0, 1.0),
    "sine +/-5 um 1 Hz": Waveform("sine", 5e-6, 0.0, 1.0),
    "square 0-50 um 1 Hz": Waveform("square", 25e-6, 25e-6, 1.0, 0.01),
    "triangle +/-50 um 10 Hz": Waveform("triangle", 50e-6, 0.0, 10.0, 0.01),
}
OFF = {"feedforward": "none", "learning": "off"}
LAYERS = {  # over the demo's controller parameters
    "pi": {"mode": "pi", **OFF},
    "pi + feedforward": {"mode": "pi", **OFF, "feedforward": "hysteresis"},
    "pi + learning": {"mode": "pi", **OFF, "learning": "repetitive"},
    "pi + feedforward + learning": {"mode": "pi", "feedforward": "hysteresis",
                                    "learning": "repetitive"},
    "adaptive": {"mode": "adaptive", **OFF},
    "adaptive + feedforward": {"mode": "adaptive", **OFF, "feedforward": "hysteresis"},
    "adaptive + learning": {"mode": "adaptive", **OFF, "learning": "repetitive"},
    "adaptive + feedforward + learning": {"mode": "adaptive", "feedforward": "hysteresis",
                                          "learning": "repetitive"},
}
SKIPPED = ("paper",)  # the paper's own stage: other units and gains than the px300 family


def stages(names: list[str] | None) -> list[tuple[str, str]]:
    """(preset, perturbation) pairs: the named ones ('px300' or 'px300:mass+20'), or every
    preset but SKIPPED and px300 with each quantity +/-20 %."""
    if names:
        return [tuple(name.split(":", 1)) if ":" in name else (name, "") for name in names]
    return ([(name, "") for name in PRESETS if name not in SKIPPED]
            + [("px300", f"{q}{sign}20") for q in PERTURBATIONS for sign in "+-"])


def rms_error(preset: str, perturbation: str, controller: dict, waveform: Waveform,
              duration: float) -> float:
    """RMS of reference - measured displacement [m] over the last second of the run."""
    run = simulate(Scenario(get_preset(preset, perturbation), controller, waveform, duration))
    tail = run.time >= duration - 1.0 - 1e-9
    return float(np.sqrt(np.mean((run.reference[tail] - run.displacement[tail]) ** 2)))


def run(args: argparse.Namespace) -> int:
    demo = config_parameters("px300_demo.yaml", "controller")
    layers = [name for name in LAYERS if not args.layer or name in args.layer]
    rows = []
    for preset, perturbation in stages(args.stage):
        for layer in layers:
            row = {"stage": preset + (f" {perturbation}" if perturbation else ""),
                   "controller": layer}
            for reference, waveform in REFERENCES.items():
                error = rms_error(preset, perturbation, {**demo, **LAYERS[layer]}, waveform,
                                  args.duration)
                row[f"{reference} [nm]"] = round(error * 1e9, 1)
            print(row, flush=True)
            rows.append(row)
    return finish("control", rows, args.json, duration_s=args.duration,
                  window="the last 1 s of each run", config="config/px300_demo.yaml")
