"""Bags of another rosbag2 writer (rosbags', as `ros2 bag record` writes them: MCAP or sqlite3)
read back as the same Run as the package's own bag of the same messages."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.reader import read_bag
from piezo_control.bags.runs import read_run, write_run
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

SCENARIO = Scenario(PX300, dict(mode="adaptive", voltage_min=-7.5, voltage_max=7.5,
                                regressor="desired", k1=300.0, k2=100.0, beta_3=1e5),
                    Waveform("square", 25e-6, 25e-6, 2.0), 0.6)


def rewrite(source: Path, target: Path, storage: StoragePlugin) -> None:
    """Every message of ``source`` into a new bag written by rosbags, in the same order."""
    typestore = get_typestore(Stores.ROS2_JAZZY)
    with Writer(target, version=9, storage_plugin=storage) as writer:
        connections = {}
        for topic, msgtype, log_time, data in read_bag(source):
            if topic not in connections:
                connections[topic] = writer.add_connection(topic, msgtype, typestore=typestore)
            writer.write(connections[topic], log_time, data)


@pytest.mark.parametrize("storage", [StoragePlugin.MCAP, StoragePlugin.SQLITE3],
                         ids=["mcap", "sqlite3"])
def test_a_bag_of_another_writer_reads_as_ours(tmp_path: Path, storage: StoragePlugin) -> None:
    ours = write_run(simulate(SCENARIO), tmp_path / "ours")
    rewrite(ours, tmp_path / "theirs", storage)
    expected, got = read_run(ours), read_run(tmp_path / "theirs")
    assert got.time.size == SCENARIO.samples
    for name in ("time", "reference", "displacement", "command"):
        assert np.array_equal(getattr(got, name), getattr(expected, name)), name
    assert got.state.keys() == expected.state.keys()
    for name, values in expected.state.items():
        assert np.array_equal(got.state[name], values, equal_nan=True), name
