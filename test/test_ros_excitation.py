"""The excitation node through DDS with a lockstep plant and a recorder: the bag holds the
identification program, each command paired with its sample by the plant's effort, and the
stage's record equals the offline stage under those commands, to the bit."""

from __future__ import annotations

import subprocess
from pathlib import Path

import numpy as np

from piezo_control.analysis.simulation import open_loop_run
from piezo_control.bags.runs import read_run
from piezo_control.plant.presets import PX300
from piezo_control.references.excitation import program_commands
from piezo_control.ros.processes import node_command, running, write_params_file

DURATION = 3.0  # [s] of sim time: the friction section's first half
SAMPLES = round(DURATION * 1000)


def record_identification(env: dict[str, str], tmp_path: Path) -> Path:
    """The recorder, the excitation and a lockstep plant of DURATION; the bag, once all exited
    cleanly (the recorder on sim time, as lockstep has every node but the plant)."""
    bag = tmp_path / "identification"
    params = write_params_file(tmp_path / "params.yaml", {
        "plant": {"clock_mode": "lockstep", "lockstep_duration": DURATION,
                  "lockstep_subscribers": 2},  # the excitation and the recorder
        "excitation": {"use_sim_time": True},
        "recorder": {"output": str(bag), "use_sim_time": True}})
    args = ["--params-file", str(params)]
    with running([("recorder", args), ("excitation", args), ("plant", args)], env,
                 tmp_path) as (recorder, excitation, plant):
        plant.wait(120)  # an episode of DURATION, then the lockstep plant exits
        excitation.wait(30)  # once no sample came for PLANT_GONE
    assert plant.returncode == 0 and excitation.returncode == 0
    said = (tmp_path / "1_excitation.log").read_text()
    assert "the samples stopped at" in said and "the record is incomplete" in said
    return bag


def check_identification_record(bag: Path) -> None:
    """Every sample in the bag, its held command the program's, its displacement the offline
    stage's under those commands."""
    run = read_run(bag)
    assert run.time.size == SAMPLES  # k = 0 .. DURATION / T - 1
    held = run.command[:-1]  # the plant's effort: the command held after each sample
    # 0 V until the recorder's voltage_command subscription is there, then the program
    start = int(np.flatnonzero(held)[0]) - 1
    assert np.array_equal(held, np.concatenate([np.zeros(start), program_commands(1e-3)])[
        :SAMPLES - 1])
    replay = open_loop_run(PX300, held)
    assert np.array_equal(replay.displacement, run.displacement[:-1])


def test_the_recorded_program_is_the_offline_stage_under_its_commands(ros_env, tmp_path):
    check_identification_record(record_identification(ros_env, tmp_path))


def test_the_excitation_refuses_a_bad_amplitude_in_one_line(ros_env):
    result = subprocess.run(node_command("excitation", ["-p", "amplitude:=20.0"]),
                            capture_output=True, text=True, timeout=60, stdin=subprocess.DEVNULL,
                            env=ros_env)
    assert result.returncode == 2
    assert result.stderr.strip().splitlines()[-1].startswith("error:")
    assert "amplitude" in result.stderr and "Traceback" not in result.stderr
