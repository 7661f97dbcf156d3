"""The coupling of eq. (C1) identified from an open-loop record that drives one axis at a time:
offline, and by `piezo identify` on a bag of it, as the controller of several joints takes it."""

from __future__ import annotations

import numpy as np
import yaml

from piezo_control.analysis.scan_coupling import (
    coupling_excitation,
    coupling_from_record,
    excited_readings,
)
from piezo_control.bags.scan_runs import write_axes_record
from piezo_control.cli import main as cli
from piezo_control.control.config import ControllerConfig
from piezo_control.plant.axes import PX300_XY, MultiAxisStage

PERIOD = 1e-3  # [s]


def test_piezo_identify_writes_the_coupling_of_a_bag_driving_one_axis_at_a_time(
        tmp_path, capsys) -> None:
    program = coupling_excitation(2, PERIOD)
    readings = excited_readings(MultiAxisStage(PX300_XY), program, PERIOD)
    bag = write_axes_record(tmp_path / "bag", PX300_XY.joints, readings, program, PERIOD)
    out = tmp_path / "coupling.yaml"
    assert cli.main(["identify", str(bag), "--output", str(out)]) == 0
    values = yaml.safe_load(out.read_text())["/**/controller"]["ros__parameters"]
    # the bag's record: every sample but the last, whose command no later sample holds
    fitted = coupling_from_record(readings[:, :-1], program[:, :-1], PERIOD)
    assert values == {"joints": ["x", "y"], "coupling": fitted.ravel().tolist()}
    np.testing.assert_allclose(fitted, np.array(PX300_XY.coupling.matrix), rtol=0.05)
    config = ControllerConfig.of(values)  # as the controller takes it
    assert list(config.joints) == ["x", "y"] and list(config.coupling) == values["coupling"]
    assert "wrote" in capsys.readouterr().out


def test_a_record_driving_both_axes_at_once_is_refused(tmp_path, capsys) -> None:
    program = coupling_excitation(2, PERIOD)
    both = program + program[::-1]  # each axis's sine on both
    readings = excited_readings(MultiAxisStage(PX300_XY), both, PERIOD)
    bag = write_axes_record(tmp_path / "bag", PX300_XY.joints, readings, both, PERIOD)
    assert cli.main(["identify", str(bag), "--output", str(tmp_path / "c.yaml")]) != 0
    assert "no excitation of one axis at a time" in capsys.readouterr().err
