"""`piezo tune --live` against a real plant node in real time: it starts the excitation and
the recorder on the running plant, records the program, fits and tunes, in one command."""

from __future__ import annotations

import re
import time

import yaml

from piezo_control.cli import main as piezo
from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.params.spec import validated
from piezo_control.references.excitation import program_duration
from piezo_control.ros.processes import start_node, stop

WALL = 60.0  # [s] the brief's bound on one --live tune here


def test_piezo_tune_live_tunes_a_running_plant_in_one_command(ros_env, tmp_path, capsys):
    plant = start_node("plant", [], ros_env, tmp_path / "plant.log")
    start = time.monotonic()
    try:
        code = piezo.main(["tune", "--live", "--output", str(tmp_path / "tuned.yaml")])
    finally:
        stop(plant)
    wall = time.monotonic() - start
    assert code == 0, capsys.readouterr().err
    text = (tmp_path / "tuned.yaml").read_text()
    params = yaml.safe_load(text)["/**/controller"]["ros__parameters"]
    assert validated(CONTROLLER_PARAMS, params, True) == params
    ControllerConfig.of(params)
    # px300's first mode, from the real-time record: 168-170 Hz small signal
    mode = float(re.search(r"first mode ([0-9.]+) Hz", text)[1])
    assert 160.0 < mode < 180.0
    assert (tmp_path / "tuned.bag").is_dir()
    assert program_duration() < wall < WALL
