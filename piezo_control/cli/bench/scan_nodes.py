"""`piezo bench scan --nodes`: the scans of docs/scanning.md through the nodes, measured from
outside the loop: plant (px300_xy), reference_generator and controller in three processes at
normal priority with config/px300_demo.yaml on each axis, the coupling identified offline
(eq. (D1)), ``learning_period`` 0 (the learning takes the generator's frame); a recorder in a
fourth process writes the bag of the scan's topics (displacement, reference, voltage_commands),
read back as `piezo analyze --scan` reads it
(piezo_control.bags.scan_runs), its last whole frame measured after ``--frames`` frames.

Each row says the share of the 1 kHz samples the plant published over the run (its stamps: a
loop that falls behind real time skips samples and the learning sees a frame with holes) and
the commands the controller published for them.
"""

from __future__ import annotations

import argparse
import os
import random
import tempfile
import time
from pathlib import Path
from typing import Any

from piezo_control.analysis.scan_metrics import path_error, raster_errors
from piezo_control.analysis.scan_simulation import identify_coupling
from piezo_control.bags import cdr
from piezo_control.bags.reader import read_bag
from piezo_control.bags.scan_runs import read_scan_run
from piezo_control.cli.bench.common import PERIOD, finish
from piezo_control.experiments.scanning import NANO, PATH_TARGET, RASTERS, SIZE
from piezo_control.params.files import config_file
from piezo_control.params.interface import DISPLACEMENT, REFERENCE, VOLTAGE_COMMANDS
from piezo_control.plant.axes import PX300_XY
from piezo_control.ros.processes import running

STARTUP = 60.0  # [s] at most for the plant to start sampling (it says so), the frames after
XY = "joints:=['x', 'y']"  # quoted: YAML reads a bare y as true
# What the recorder takes: the scan and its commands, not controller_state (2 kHz for two
# joints, which would double the recorder's share of the two CPUs the loop runs on)
RECORDED = f"topics:=['{DISPLACEMENT}', '{REFERENCE}', '{VOLTAGE_COMMANDS}']"
SPIRAL = ("spiral", 25.0, 25, PATH_TARGET)  # (kind, rate [Hz], turns a frame, target)


def coupling_parameter() -> str:
    """``coupling:=[...]``: C_hat identified offline, one axis at a time, row-major."""
    values = ", ".join(repr(round(float(c), 5)) for c in identify_coupling(PX300_XY).ravel())
    return f"coupling:=[{values}]"


def record(kind: str, rate: float, lines: int, frames: int, bag: Path, log_dir: Path,
           coupling: str) -> None:
    """Run the loop and its recorder for ``frames`` frames of wall time (and a second) after
    the plant started sampling."""
    params = ["--params-file", str(config_file("px300_demo.yaml"))]
    scan = ["-p", f"waveform:={kind}", "-p", f"amplitude:={SIZE / 2!r}", "-p",
            f"frequency:={rate!r}", "-p", f"lines:={lines}"]
    nodes = [("recorder", ["-p", f"output:={bag}", "-p", RECORDED]),
             ("plant", [*params, "-p", "preset:=px300_xy", "-p", XY]),
             ("reference_generator", [*params, "-p", XY, *scan]),
             ("controller", [*params, "-p", XY, "-p", coupling, "-p", "learning_period:=0.0"])]
    env = {**os.environ, "PIEZO_REALTIME": "0", "ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST",
           "ROS_DOMAIN_ID": os.environ.get("ROS_DOMAIN_ID", str(random.randrange(20, 200)))}
    with running(nodes, env, log_dir):
        plant_log, deadline = log_dir / "1_plant.log", time.monotonic() + STARTUP
        while "sampling" not in plant_log.read_text() and time.monotonic() < deadline:
            time.sleep(0.2)
        time.sleep(frames * lines / rate + 1.0)


def sample_shares(bag: Path) -> tuple[float, float]:
    """(samples published / 1 kHz samples over their stamps, commands / samples) of the bag."""
    stamps, commands = [], 0
    for topic, _, _, data in read_bag(bag, [f"/{DISPLACEMENT}", f"/{VOLTAGE_COMMANDS}"]):
        if topic == f"/{DISPLACEMENT}":
            stamps.append(cdr.parse_joint_state(data)[0])
        else:
            commands += 1
    span = (max(stamps) - min(stamps)) * 1e-9 / PERIOD + 1.0
    return len(stamps) / span, commands / len(stamps)


def scan_row(kind: str, rate: float, lines: int, target: str, frames: int, work: Path,
             coupling: str) -> dict[str, Any]:
    """One case recorded and measured."""
    bag, log_dir = work / f"{kind}_{rate:g}hz", work / f"{kind}_{rate:g}hz_logs"
    log_dir.mkdir()
    record(kind, rate, lines, frames, bag, log_dir, coupling)
    run = read_scan_run(bag, kind, rate, lines)
    samples, commands = sample_shares(bag)
    row: dict[str, Any] = {"scan": f"{kind} {rate:g} Hz, {lines}"
                           f" {'lines' if kind == 'raster' else 'turns'}"}
    if kind == "raster":
        for error in raster_errors(run):
            row[f"{error.joint}_rms_nm"] = error.rms * NANO
            row[f"{error.joint}_peak_nm"] = error.peak * NANO
    else:
        error = path_error(run)
        row.update(path_rms_nm=error * NANO, path_percent=100.0 * error / SIZE)
    return {**row, "samples_share": samples, "commands_share": commands, "target": target,
            "bag": str(bag)}


def run(args: argparse.Namespace) -> int:
    work = Path(tempfile.mkdtemp(prefix="piezo_bench_scan_nodes_"))
    load = os.getloadavg()
    print(f"three processes and a recorder, normal priority, {config_file('px300_demo.yaml')}"
          f" on each axis; load average {load[0]:.1f}; bags and logs in {work}")
    coupling = coupling_parameter()
    cases = [*(("raster", rate, args.lines, target) for rate, target in RASTERS), SPIRAL]
    rows = [scan_row(kind, rate, lines, target, args.frames, work, coupling)
            for kind, rate, lines, target in cases]
    print(f"load average {os.getloadavg()[0]:.1f} at the end")
    return finish("scan", rows, args.json, frames=args.frames, nodes="three processes",
                  window="the last whole frame; a raster's central 80 % of each line",
                  config="config/px300_demo.yaml on each axis", stage="px300_xy",
                  load_average=[round(load[0], 1), round(os.getloadavg()[0], 1)])
