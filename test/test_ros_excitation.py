"""The excitation node through DDS with a lockstep plant and a recorder: the bag holds the
identification program, each command paired with its sample by the plant's effort, and the
stage's record equals the offline stage under those commands, to the bit. In real time its
forecast (voltage_command_forecast) reaches the plant, which steps on it."""

from __future__ import annotations

import subprocess
import time
from pathlib import Path

import numpy as np

from piezo_control.analysis.simulation import open_loop_run
from piezo_control.bags.runs import read_run
from piezo_control.plant.presets import PX300
from piezo_control.references.excitation import program_commands
from piezo_control.ros.processes import node_command, running, write_params_file

PROGRAM_RUN = 1.5  # [s] of the program in real time, from the recorder's first sample
FORECAST_SAMPLES = 1000  # [periods] at least this far into the program, by the stamps
# of the program's samples, at least this share stepped on a forecast: on two loaded cores the
# excitation's stalls outrun some
FORECAST_SHARE = 0.5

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


def test_in_real_time_a_plant_that_hears_no_command_steps_on_the_programs_forecast(ros_env,
                                                                                    tmp_path):
    """The plant's voltage_command remapped to a topic nobody publishes: every command it
    takes is late, so it steps on the excitation's forecast (every 10 ms, 50 ms ahead). Its
    effort, the command it held, is the program's command for each sample (by its stamp,
    through the plant's own skipped ticks) wherever a forecast reached that far; where a stall
    of the excitation outran it, the 0 V the plant started with, never another sample's."""
    bag = tmp_path / "forecast"
    params = write_params_file(tmp_path / "params.yaml", {
        "plant": {"wait_for_controller": False},
        "excitation": {"subscribers": 1, "forecast_horizon": 0.05},
        "recorder": {"output": str(bag), "topics": ["displacement", "voltage_command"]}})
    args = ["--params-file", str(params)]
    with running([("recorder", args), ("excitation", args),
                  ("plant", [*args, "-r", "voltage_command:=unheard"])], ros_env, tmp_path):
        recorder_log = tmp_path / "0_recorder.log"
        deadline = time.monotonic() + 60.0
        # the plant's samples and the excitation's commands both recorded: the program starts
        # once its publisher sees the recorder (on a loaded machine well after the plant's)
        while not all(kind in recorder_log.read_text() for kind in (
                "(sensor_msgs/msg/JointState)", "(std_msgs/msg/Float64)")):
            assert time.monotonic() < deadline, "the recorder never heard plant and excitation"
            time.sleep(0.1)
        time.sleep(PROGRAM_RUN)
    run = read_run(bag)
    stamps = np.round(run.time / 1e-3).astype(int)[:-1]  # [periods]
    held = run.command[:-1]
    forecast = held != 0.0  # the plant heard no command: only a forecast gives it one
    commands = program_commands(1e-3)
    # the program's start [periods]: the one that puts the first of them on its own sample
    first = int(np.flatnonzero(forecast)[0])
    starts = stamps[first] - np.flatnonzero(commands == held[first])
    index = stamps - max(starts, key=lambda start: np.sum(
        commands[np.clip(stamps - start, 0, commands.size - 1)] == held))
    assert index[-1] >= FORECAST_SAMPLES
    assert np.array_equal(held[forecast], commands[index[forecast]])
    assert np.mean(forecast[index >= 0]) > FORECAST_SHARE
