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


def test_the_forecast_of_several_joints_is_each_joints_on_one_schedule() -> None:
    config = ControllerConfig.of({**DEMO, "learning": "none", "joints": ["x", "y"],
                                  "coupling": COUPLING, "start_ramp": 0.005})
    options = {"clock": time.monotonic, "listening": lambda: True}
    both = MultiJointRuntime(config, log=lambda level, message: None, **options)
    alone = [ControllerRuntime(ControllerConfig.of({  # each joint alone, a forecast when asked
        **DEMO, "learning": "none", "joint": joint, "start_ramp": 0.005, "forecast_period": 0.0}),
        sim_time=False, **options) for joint in ("x", "y")]
    d = np.linalg.inv(np.reshape(COUPLING, (2, 2)))
    due = []
    for k in range(60):
        t = k * 1e-3
        point = ((20e-6 * np.sin(20 * t), 10e-6 * t), (4e-4 * np.cos(20 * t), 1e-5), (0.0, 0.0))
        both.on_reference(k * 1_000_000, ["x", "y"], point)
        own = tuple(tuple(d @ np.array(row)) for row in point)
        # at k = 35 y's reading is NaN (D m is NaN on both): the sample dropped, no forecast
        readings = (1e-6 * k, np.nan if k == 35 else -0.5e-6 * k)
        decoupled = tuple(d @ np.array(readings))
        both.on_displacement(k * 1_000_000, ["x", "y"], readings)
        forecast = both.forecast(k * 1_000_000)
        for runtime in alone:
            runtime.on_reference(k * 1_000_000, ["x", "y"], own)
            runtime.on_displacement(k * 1_000_000, ["x", "y"], decoupled)
        if forecast is None:
            continue
        due.append(k)
        # each joint's commands those its runtime forecasts alone, point-major (to the rounding
        # of D m, here a product of another shape)
        offsets, commands = forecast
        for i, runtime in enumerate(alone):
            own_offsets, own_commands = runtime.forecast(k * 1_000_000)
            assert offsets == own_offsets and len(commands) == 2 * len(offsets)
            np.testing.assert_allclose(commands[i::2], own_commands, rtol=1e-12, atol=0.0)
    # after the start ramp every forecast_period (10 samples); the one the drop left out
    # follows the next sample, the schedule from it
    assert due == [5, 15, 25, 36, 46, 56]


def test_forecast_period_is_the_joints_schedule_and_checked_as_for_one() -> None:
    config = ControllerConfig.of({**DEMO, "joints": ["x", "y"], "coupling": COUPLING})
    said: list[str] = []
    both = MultiJointRuntime(config, clock=time.monotonic, listening=lambda: True,
                             log=lambda level, message: said.append(message))
    both.configure({"forecast_period": 0.02})
    assert both.config.forecast.forecast_period == 0.02
    assert "set forecast_period: 0.01 -> 0.02" in said
    assert [r.law.config.forecast.forecast_period for r in both.runtimes] == [0.0, 0.0]
    with pytest.raises(ValueError, match="must be longer than forecast_period"):
        both.configure({"forecast_horizon": 0.015})  # a set each joint alone would take
    assert [r.law.config.forecast.forecast_horizon for r in both.runtimes] == [0.03, 0.03]


def test_a_late_step_of_several_axes_takes_each_axis_forecast_command() -> None:
    runtime = MultiAxisPlantRuntime(PlantConfig.of({"preset": "px300_xy"}))
    runtime.tick(0, 0.0, 0)
    runtime.on_commands([1.0, -2.0], 0.0)
    runtime.tick(1, 1e-3, 1_000_000)
    offsets = [1_000_000, 2_000_000]
    commands = [1.5, -2.5, 1.75, -2.75]  # point-major: (x, y) at +1 ms, at +2 ms
    runtime.on_forecast(1_000_000, lambda: (["x", "y"], offsets, commands))
    runtime.on_commands([1.1, -2.1], 1e-3)  # the answer to sample 1
    runtime.tick(2, 2e-3, 2_000_000)  # answered: its commands
    assert runtime.applied == (1.1, -2.1)
    runtime.tick(3, 3e-3, 3_000_000)  # sample 2's commands late: those forecast for it
    assert runtime.applied == (1.5, -2.5)
    runtime.on_forecast(9_000_000, lambda: (["x", "y"], offsets, commands))  # from the future
    runtime.on_forecast(2_000_000, lambda: (["y", "x"], offsets, commands))  # other joints
    runtime.tick(4, 4e-3, 4_000_000)  # late again, the newest forecast refused: held
    assert runtime.applied == (1.1, -2.1)
    values = runtime.report().values
    assert values["x.forecast_steps"] == values["y.forecast_steps"] == "1"
    assert values["x.dropped_forecasts"] == values["y.dropped_forecasts"] == "2"


def test_a_forecast_of_several_joints_is_a_joint_trajectory_with_an_effort_a_joint() -> None:
    from builtin_interfaces.msg import Duration
    from rclpy.serialization import deserialize_message
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    from piezo_control.bags import cdr

    offsets, commands = [1_000_000, 2_000_000], [1.5, -2.5, 1.75, -2.75]
    msg = JointTrajectory(joint_names=["x", "y"], points=[
        JointTrajectoryPoint(effort=commands[2 * j:2 * j + 2],
                             time_from_start=Duration(nanosec=offset))
        for j, offset in enumerate(offsets)])
    msg.header.stamp.nanosec = 7
    data = cdr.CommandForecastWriter(["x", "y"], 2).pack(7, offsets, commands)
    assert deserialize_message(data, JointTrajectory) == msg
    assert cdr.parse_command_forecast(data, efforts=2) == (7, ["x", "y"], offsets, commands)
    with pytest.raises(cdr.CdrError, match="without effort a joint"):
        cdr.parse_command_forecast(cdr.CommandForecastWriter(["x"], 2).pack(7, offsets, [1, 2]),
                                   efforts=2)
