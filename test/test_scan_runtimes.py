"""The runtimes of the nodes' XY loop, without ROS: the plant of several axes and the
controller of several joints behind eq. (D1)."""

from __future__ import annotations

import time

import numpy as np
import pytest

from piezo_control.control.config import ControllerConfig
from piezo_control.control.joints_runtime import MultiJointRuntime
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.files import config_parameters
from piezo_control.plant.axes import PX300_XY, MultiAxisStage
from piezo_control.plant.axes_runtime import MultiAxisPlantRuntime
from piezo_control.plant.config import PlantConfig

DEMO = config_parameters("px300_demo.yaml", "controller")
COUPLING = [1.0, 0.01, 0.02, 1.0]


def test_the_plant_of_several_axes_steps_the_coupled_stage_on_each_axis_command() -> None:
    runtime = MultiAxisPlantRuntime(PlantConfig.of({"preset": "px300_xy"}))
    stage = MultiAxisStage(PX300_XY)
    assert runtime.tick(0, 0.0, 0) == tuple(stage.measure())
    for k in range(1, 50):
        runtime.on_commands([1.0, -2.0], 1e-3 * k)
        assert runtime.ready_to_step
        readings = runtime.tick(k, 1e-3 * k, k * 1_000_000)
        stage.step(np.array([1.0, -2.0]), 1e-3)
        assert readings == tuple(stage.measure()) and runtime.applied == (1.0, -2.0)
    runtime.on_commands([1.0], 0.05)  # one entry for two axes: dropped on both
    assert runtime.report().values["x.dropped_commands"] == "1"
    runtime.tick(50, 0.2, 50_000_000)  # no command for 0.15 s: 0 V on each axis
    assert runtime.applied == (0.0, 0.0)


@pytest.mark.parametrize(("values", "message"), [
    ({"joints": ["x"]}, "needs 2 distinct joint names"),
    ({"clock_mode": "lockstep"}, "realtime only"),
    ({"perturbation": "mass+10"}, "takes no perturbation")])
def test_a_plant_of_several_axes_refuses_what_it_cannot_run(values: dict, message: str) -> None:
    with pytest.raises(ValueError, match=message):
        PlantConfig.of({"preset": "px300_xy", **values})


def test_each_joint_steps_on_the_decoupled_reading_and_reference() -> None:
    config = ControllerConfig.of({**DEMO, "learning": "none", "joints": ["x", "y"],
                                  "coupling": COUPLING})
    options = {"clock": time.monotonic, "listening": lambda: True}
    both = MultiJointRuntime(config, log=lambda level, message: None, **options)
    alone = [ControllerRuntime(ControllerConfig.of({**DEMO, "learning": "none", "joint": joint}),
                               sim_time=False, **options) for joint in ("x", "y")]
    d = np.linalg.inv(np.reshape(COUPLING, (2, 2)))
    point = ((10e-6, -20e-6), (1e-3, 0.0), (0.0, 0.0))
    both.on_reference(0, ["y", "x"], tuple(row[::-1] for row in point))  # in either order
    own = tuple(tuple(d @ np.array(row)) for row in point)
    for runtime in alone:
        runtime.on_reference(0, ["x", "y"], own)
    for k, readings in enumerate(((1e-6, 2e-6), (3e-6, -1e-6), (4e-6, -2e-6))):
        commands = both.on_displacement(k * 1_000_000, ["x", "y"], readings)
        decoupled = tuple(d @ np.array(readings))
        expected = tuple(runtime.on_displacement(k * 1_000_000, ["x", "y"], decoupled)[1]
                         for runtime in alone)
        assert commands == expected


def test_a_coupling_must_fit_the_joints() -> None:
    with pytest.raises(ValueError, match="coupling must have 4 entries"):
        ControllerConfig.of({"joints": ["x", "y"], "coupling": [1.0, 0.02]})


def test_the_generator_switches_to_a_scan_live_its_frame_from_then() -> None:
    from piezo_control.references.config import ReferenceConfig
    from piezo_control.references.runtime import ReferenceRuntime
    from piezo_control.references.scan import ScanPattern

    runtime = ReferenceRuntime(ReferenceConfig.of({}))
    runtime.point(250)  # the sine up to sample 250
    runtime.configure({"waveform": "raster", "amplitude": 50e-6, "frequency": 10.0, "lines": 10})
    pattern = ScanPattern("raster", 100e-6, 10.0, 10)
    for k in (250, 300, 1234):
        (x, y), (vx, vy), (ax, ay) = runtime.scan_point(k)[0]
        expected = pattern.points(np.array([(k - 250) * 1e-3]))[:, :, 0]
        np.testing.assert_allclose((x, vx, ax, y, vy, ay), (*expected[0], *expected[1]),
                                   rtol=1e-9, atol=1e-12)  # k T - 250 T, rounded
    runtime.configure({"waveform": "sine"})
    assert runtime.config.scan is None and runtime.point(1300)[0].position != 0.0
    with pytest.raises(ValueError, match="real time only"):
        ReferenceRuntime(ReferenceConfig.of({}), scans=False).configure({"waveform": "spiral"})


def test_learning_period_0_takes_the_generators_scan_frame_and_a_new_scan_clears_it() -> None:
    from piezo_control.references.config import ReferenceConfig

    config = ControllerConfig.of({**DEMO, "learning_period": 0.0, "joints": ["x", "y"],
                                  "coupling": COUPLING})
    both = MultiJointRuntime(config, clock=time.monotonic, listening=lambda: True,
                             log=lambda level, message: None)
    generator = ReferenceConfig.of({}).values()
    both.on_generator_parameters(generator)  # the default sine at 1 Hz
    assert [runtime.law.gains.learning.period for runtime in both.runtimes] == [1.0, 1.0]
    both.on_generator_parameters({"waveform": "raster", "frequency": 25.0, "lines": 10})
    raster = [runtime.law.gains.learning for runtime in both.runtimes]
    assert [(g.period, g.samples) for g in raster] == [(0.4, 400), (0.4, 400)]
    both.on_generator_parameters({"waveform": "spiral"})  # the same frame, another shape
    spiral = [runtime.law.gains.learning for runtime in both.runtimes]
    assert [g.period for g in spiral] == [0.4, 0.4]
    assert all(s.key != r.key for s, r in zip(spiral, raster))
