"""An XY loop over DDS: the plant of px300_xy (one displacement of joints x and y), the
reference generator's scans (one point naming both) switched live, and the controller of both
joints (commands together on voltage_commands)."""

from __future__ import annotations

import numpy as np
from ros_helpers import PI_LOOP, ROOT, STARTUP_TIMEOUT, TopicLog, stop_all

AMPLITUDE = 20e-6  # [m] half the span: a 40 x 40 um raster, a 40 um spiral
XY = ("-p", "joints:=['x', 'y']")  # quoted: YAML reads a bare y as true
SCAN = {"waveform": "raster", "amplitude": AMPLITUDE, "frequency": 2.0, "lines": 4}  # 2 s frames


def test_an_xy_loop_follows_a_raster_then_a_spiral_switched_live(
        ros_env, ros_client, tmp_path) -> None:
    from std_msgs.msg import Float64MultiArray

    from piezo_control.ros.processes import start_node

    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    scan = [arg for name, value in SCAN.items() for arg in ("-p", f"{name}:={value!r}")]
    nodes = {"plant": [*params, "-p", "preset:=px300_xy", *XY],
             "reference_generator": [*params, *XY, *scan],
             "controller": [*params, *XY, *PI_LOOP,
                            "-p", "coupling:=[1.0, 0.00987, 0.02007, 1.0]"]}
    processes = [start_node(name, args, ros_env, tmp_path / f"{name}.log")
                 for name, args in nodes.items()]
    log = TopicLog(ros_client, "displacement")
    commands: list[tuple[float, ...]] = []
    command_log = ros_client.node.create_subscription(
        Float64MultiArray, "voltage_commands", lambda m: commands.append(tuple(m.data)), 1000)
    try:
        assert ros_client.spin_until(lambda: len(log.rows) > 500, STARTUP_TIMEOUT), "\n".join(
            p.read_text() for p in tmp_path.glob("*.log"))
        ros_client.spin_for(1.0)  # the start ramp
        log.take()
        ros_client.spin_for(2.0)  # a frame of the raster
        _, raster = log.take()
        ros_client.set_or_raise("/reference_generator", {"waveform": "spiral"})
        ros_client.spin_for(0.5)
        log.take()
        ros_client.spin_for(2.0)  # out and back in: a frame of the spiral
        _, spiral = log.take()
        assert log.names == ["x", "y"] and commands and all(len(c) == 2 for c in commands)
        x, y = raster["x"], raster["y"]
        print(f"\nraster: x {1e6 * x.min():.1f}..{1e6 * x.max():.1f} um, y {1e6 * y.min():.1f}.."
              f"{1e6 * y.max():.1f} um; spiral: radius up to"
              f" {1e6 * np.hypot(spiral['x'], spiral['y']).max():.1f} um")
        # PI, which tolerates commands that arrive samples late (as test_ros_two_axes), and
        # loose bounds, for a loaded 2-core machine (its stalls stop the stage where it is):
        # each joint follows its own axis of each scan.
        assert 1.8 * AMPLITUDE < np.ptp(x) < 2.5 * AMPLITUDE  # each line's trace and retrace
        assert 1.5 * AMPLITUDE < np.ptp(y) < 2.5 * AMPLITUDE  # the lines stepped over a frame
        radius = np.hypot(spiral["x"], spiral["y"])
        assert 0.6 * AMPLITUDE < radius.max() < 1.5 * AMPLITUDE  # the diameter is 2 AMPLITUDE
        assert radius.min() < 0.5 * AMPLITUDE  # back to the centre
    finally:
        ros_client.node.destroy_subscription(command_log)
        ros_client.node.destroy_subscription(log.subscription)
        codes = stop_all(processes)
    assert codes == [0, 0, 0]
