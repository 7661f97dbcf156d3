"""`piezo bench tune`: `piezo tune --live` and the loop it tunes, in real time, on px300 and on
stages of the model family no one tuned (the plant's ``stage_seed``).

For each stage: the plant node alone; `piezo tune --live --output` in a process of its own, as
a user runs it (its wall time measured); then the reference generator and the controller with
the tuned file, three processes at normal priority. An outside subscriber of controller_state
measures each standard reference (piezo_control.tuning.prediction.STANDARD) after
``--duration`` s of learning: the RMS error over the WINDOW after it, the 25 Hz triangle on the
central 80 % of each line, against its target (the +/-50 um sine's with the stage's sensor
noise). Beside it, the offline core's figure of the same tuned file on the same stage.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import yaml

from piezo_control.cli.bench.common import finish
from piezo_control.cli.bench.tracking import StateLog, measured, wave_parameters
from piezo_control.plant.presets import PX300, PX300_SENSOR_GAIN, Preset
from piezo_control.plant.random_stages import HELD_OUT_SEEDS, draw_stage
from piezo_control.tuning.prediction import FAST_TRIANGLE, LINE_SHARE, STANDARD, targets, tracking

WINDOW = 2.0  # [s] after the learning, each figure's
TUNE_TIMEOUT = 180.0  # [s] for one `piezo tune --live`


def stages(names: list[str] | None) -> list[tuple[str, Preset, list[str]]]:
    """(name, the true stage, the plant's ros args) of each ``--stage``: 'px300' or a seed of
    the family; px300 and the held-out seeds by default."""
    chosen = names or ["px300", *map(str, HELD_OUT_SEEDS)]
    result = []
    for name in chosen:
        if name == "px300":
            result.append((name, PX300, []))
        elif name.isdigit():
            result.append((f"random{name}", draw_stage(int(name)), ["-p", f"stage_seed:={name}"]))
        else:
            raise SystemExit(f"piezo bench tune: --stage {name!r} is neither px300 nor a seed")
    return result


def line_error(name: str, record: dict[str, np.ndarray]) -> np.ndarray:
    """The error [m] the figure is taken on: on the fast triangle only where its reference is
    in the central LINE_SHARE of its span (its line at constant speed), else all of it."""
    error = record["error"]
    if name != FAST_TRIANGLE:
        return error
    wave = STANDARD[name]
    return error[np.abs(record["reference"] - wave.offset) <= LINE_SHARE * wave.amplitude]


def run(args: argparse.Namespace) -> int:
    rows: list[dict[str, object]] = []
    log_root = Path(tempfile.mkdtemp(prefix="piezo_bench_tune_"))
    print(f"normal priority, three processes; logs {log_root}")
    for name, preset, plant_args in stages(args.stage):
        rows.extend(stage_rows(name, preset, plant_args, args.duration, log_root / name))
    return finish("tune", rows, args.json, learning_time_s=args.duration, window_s=WINDOW,
                  priority="normal")


def stage_rows(name: str, preset: Preset, plant_args: list[str], learning: float,
               log_dir: Path) -> list[dict[str, object]]:
    """One stage: tuned live, then every standard reference on the tuned loop."""
    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import running, start_node, stop

    log_dir.mkdir(parents=True)
    env = {**os.environ, "PIEZO_REALTIME": "0"}
    tuned = log_dir / "tuned.yaml"
    plant = start_node("plant", plant_args, env, log_dir / "plant.log")
    try:
        print(f"{name} ({preset.description or preset.name}): piezo tune --live ...", flush=True)
        started = time.monotonic()
        with open(log_dir / "tune.log", "w") as out:
            done = subprocess.run([sys.executable, "-m", "piezo_control.cli", "tune", "--live",
                                   "--output", str(tuned)], env=env, stdout=out,
                                  stderr=subprocess.STDOUT, timeout=TUNE_TIMEOUT, check=False)
        tune_wall = time.monotonic() - started
        if done.returncode != 0:
            print(f"piezo tune --live failed ({done.returncode}); see {log_dir / 'tune.log'}")
            return [{"stage": name, "reference": "piezo tune --live", "failed": done.returncode}]
        controller = yaml.safe_load(tuned.read_text())["/**/controller"]["ros__parameters"]
        offline = tracking(preset, controller)
        goals = targets(preset.chain.sensor.noise_std / PX300_SENSOR_GAIN)
        rows = []
        with running([("reference_generator", []),
                      ("controller", ["--params-file", str(tuned)])], env, log_dir):
            client = RosClient("piezo_bench_tune")
            try:
                log = StateLog(client)
                if not client.spin_until(lambda: len(log.states.messages) > 100, 30.0):
                    print(f"no controller_state after 30 s; see {log_dir}")
                    return [{"stage": name, "reference": "loop", "failed": 1}]
                for reference, wave in STANDARD.items():
                    print(f"  {reference}: {learning:g} s of learning ...", flush=True)
                    client.set_or_raise("/reference_generator", wave_parameters(wave))
                    client.spin_for(learning)
                    record = measured(log, client, WINDOW)
                    rms = float(np.sqrt(np.mean(line_error(reference, record) ** 2)))
                    rows.append({"stage": name, "reference": reference,
                                 "rms_nm": 1e9 * rms, "target_nm": 1e9 * goals[reference],
                                 "offline_nm": 1e9 * offline[reference],
                                 "received": int(record["stamp"].size),
                                 "stale_steps": int(record.get("stale_steps", -1)),
                                 "tune_wall_s": round(tune_wall, 1)})
            finally:
                client.close()
        return rows
    finally:
        stop(plant)
