"""`piezo analyze --joint`: a bag of another joint's loop is read by that joint's name."""

from __future__ import annotations

import json

import numpy as np
import pytest

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.runs import write_run
from piezo_control.cli.analyze import main as analyze
from piezo_control.plant.presets import PX300
from piezo_control.references.config import ReferenceConfig


def test_analyze_reads_the_given_joint(tmp_path):
    run = simulate(Scenario(PX300, {}, ReferenceConfig.of().wave, 1.5))
    bag = write_run(run, tmp_path / "x_run", joint="x")
    out = tmp_path / "analysis"
    assert analyze([str(bag), "--joint", "x", "--skip", "0.5", "--out", str(out)]) == 0
    metrics = json.loads((out / "metrics.json").read_text())["x_run"]
    error = (run.reference - run.displacement)[run.time >= 0.5]
    assert metrics["rms_error"] == pytest.approx(float(np.sqrt(np.mean(error**2))), rel=1e-6)
