"""`piezo demo`: the closed loop over DDS in three processes, one table of the controller's
layers: PI, adaptive, + friction feedforward, + learning (docs/control.md).

The nodes start once with config/px300_demo.yaml; each case is then selected live through the
nodes' parameter services (as `ros2 param set` would): the reference's waveform and the
controller's mode and layers change on the running loop, bumplessly. After one period for the
transient (SETTLE_LEARNING for the learning), the tracking error is read from the controller's
controller_state stream.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from piezo_control.cli.verb import parse

if TYPE_CHECKING:
    from piezo_control.cli.controller_state import ControllerStateLog
    from piezo_control.ros.client import RosClient

DESCRIPTION = ("the closed loop over DDS: PI, adaptive, + feedforward, + learning on a sine and"
               " a square")


@dataclass(frozen=True)
class DemoCase:
    controller: str  # a key of LAYERS
    waveform: str
    amplitude: float  # [m]
    offset: float  # [m]
    frequency: float  # [Hz]


LAYERS = {  # each row's layer of piezo_control.experiments.beyond, set live
    "pi": "pi", "adaptive": "adaptive", "+ feedforward": "adaptive + feedforward",
    "+ learning": "adaptive + feedforward + learning",
}
CASES = tuple(DemoCase(layer, *reference) for reference in (
    ("sine", 50e-6, 0.0, 1.0), ("square", 25e-6, 25e-6, 1.0)) for layer in LAYERS)
# periods: the learning converges (the tracking table of experiments.beyond measures after 12 s)
SETTLE_LEARNING = 12
WARMUP = 2.0  # [s] of closed loop before the first case: discovery and first calls slow it


def run_case(client: RosClient, log: ControllerStateLog, case: DemoCase,
             periods: int) -> dict[str, float]:
    from piezo_control.analysis.metrics import max_abs, rms

    client.set_or_raise(
        "/reference_generator",
        {
            "waveform": case.waveform,
            "amplitude": case.amplitude,
            "offset": case.offset,
            "frequency": case.frequency,
        },
    )
    from piezo_control.experiments.beyond import layer_parameters

    controller = layer_parameters(LAYERS[case.controller])
    client.set_or_raise("/controller", controller, atomically=True)
    period = 1.0 / case.frequency
    learning = controller["learning"] != "none"
    client.spin_for((SETTLE_LEARNING if learning else 1) * period)  # the switch's transient
    log.clear()
    client.spin_for(periods * period)
    record = log.take()
    stamps, error, command = record["stamp"], record["error"], record["command"]
    span = (stamps[-1] - stamps[0]) if stamps.size > 1 else float("nan")
    return {
        "rms_error": rms(error),
        "max_error": max_abs(error),
        "rms_command": rms(command),
        "samples": float(stamps.size),
        "rate": (stamps.size - 1) / span,
    }


def print_table(results: list[tuple[DemoCase, dict[str, float]]]) -> None:
    header = (
        f"{'controller':<13} {'reference':<22} {'RMS error':>11} {'max error':>11}"
        f" {'RMS/ampl.':>9} {'RMS cmd':>8} {'rate':>8}"
    )
    print(header)
    print("-" * len(header))
    for case, m in results:
        ref = (
            f"{case.waveform} {1e6 * (case.offset - case.amplitude):+.0f}.."
            f"{1e6 * (case.offset + case.amplitude):+.0f} um {case.frequency:g} Hz"
        )
        print(
            f"{case.controller:<13} {ref:<22} {1e6 * m['rms_error']:8.3f} um"
            f" {1e6 * m['max_error']:8.3f} um {100 * m['rms_error'] / case.amplitude:8.2f}%"
            f" {m['rms_command']:6.3f} V"
            f" {m['rate']:6.1f}Hz"
        )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument(
        "--periods",
        type=int,
        default=2,
        help="reference periods measured per case, after one settling period (learning: 12)",
    )
    parser.add_argument(
        "--params-file",
        type=Path,
        default=None,
        help="ROS parameter file for the three nodes (default px300_demo.yaml)",
    )
    parser.add_argument("--log-dir", type=Path, default=None, help="keep the nodes' logs here")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    from piezo_control.cli.controller_state import ControllerStateLog
    from piezo_control.params.files import config_file
    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import running

    params = args.params_file or config_file("px300_demo.yaml")
    log_dir = args.log_dir or Path(tempfile.mkdtemp(prefix="piezo_demo_"))
    log_dir.mkdir(parents=True, exist_ok=True)
    ros_args = ["--params-file", str(params)]
    nodes = [(name, ros_args) for name in ("plant", "reference_generator", "controller")]
    # one axis: plant and controller take turns on one CPU unless the caller says otherwise
    env = {**os.environ, "PIEZO_LOOP_CPU": os.environ.get("PIEZO_LOOP_CPU", "auto")}
    print(f"starting plant, reference_generator and controller ({params}); logs in {log_dir}")
    with running(nodes, env=env, log_dir=log_dir) as processes:
        client = RosClient("piezo_demo")
        try:
            log = ControllerStateLog(client, ("error", "command"))
            started = time.monotonic()
            if not client.spin_until(lambda: len(log.messages) > 100, 30.0):
                dead = [p.args[4] for p in processes if p.poll() is not None]
                print(
                    f"no controller_state after 30 s (exited: {dead}); see {log_dir}",
                    file=sys.stderr,
                )
                return 1
            print(f"loop closed after {time.monotonic() - started:.1f} s")
            client.spin_for(WARMUP)
            results = []
            for number, case in enumerate(CASES, 1):
                print(f"[{number}/{len(CASES)}] {case.controller} {case.waveform} ...",
                      flush=True)
                results.append((case, run_case(client, log, case, args.periods)))
        finally:
            client.close()
    print()
    print_table(results)
    return 0
