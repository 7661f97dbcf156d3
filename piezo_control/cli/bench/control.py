"""`piezo bench control`: the tracking table of docs/control.md, offline: RMS error of each
controller layer on each reference, for every stage model of piezo_control.plant.presets and the
px300's perturbations, one configuration (config/px300_demo.yaml) for all of them
(piezo_control.experiments.beyond)."""

from __future__ import annotations

import argparse

from piezo_control.cli.bench.common import finish
from piezo_control.experiments.beyond import table


def run(args: argparse.Namespace) -> int:
    rows = table(args.stage, args.layer, args.duration)
    return finish("control", rows, args.json, duration_s=args.duration,
                  window="the last 1 s of each run", config="config/px300_demo.yaml")
