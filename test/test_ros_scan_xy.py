"""An XY loop over DDS: the plant of px300_xy (one displacement of joints x and y), the
reference generator's scans (one point naming both) switched live, and the controller of both
joints (commands together on voltage_commands, a forecast of both, a controller_state a joint,
the learning's period the generator's frame), recorded and analysed from the bag; the
controller stalled for 30 ms, the plant steps through on each axis's forecast."""

from __future__ import annotations

import json
import signal
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest
from ros_helpers import (
    FIG9_RMS_SHARE,
    PI_LOOP,
    ROOT,
    STARTUP_TIMEOUT,
    TopicLog,
    after_plant_stalls,
    stop_all,
)

from piezo_control.bags.reader import read_bag
from piezo_control.cli import main as cli

AMPLITUDE = 20e-6  # [m] half the span: a 40 x 40 um raster, a 40 um spiral
XY = ("-p", "joints:=['x', 'y']")  # quoted: YAML reads a bare y as true
SCAN = {"waveform": "raster", "amplitude": AMPLITUDE, "frequency": 2.0, "lines": 4}  # 2 s frames
# PI (as test_ros_two_axes), which tolerates commands that arrive samples late: on the wall
# clock a loaded machine delays them, and the documented adaptive law answers with overshoots
# (a 2 Hz, 40 um raster swung to +/-30 um at a load average of 9); `piezo bench scan --nodes`
# measures the documented controller. The bound on each joint's RMS error, as a share of the
# span, is PI's of the single-axis loop (FIG9_RMS_SHARE: 2 x the worst offline case).
RASTER_RMS_SHARE = FIG9_RMS_SHARE["pi"]
# What the recorder takes: the scan and its commands (controller_state, 2 kHz, this process reads)
RECORDED_TOPICS = ("displacement", "reference", "voltage_commands")
RECORDED = f"topics:={list(RECORDED_TOPICS)}"
# The bound on each joint's RMS error in the recorded frame, measured from outside the loop, its
# stalls in (the plant ran over most of the frame): below the 29 % of the span a stage standing
# still would give on x.
RECORDED_RMS_SHARE = 0.25
STALL = 0.03  # [s] the controller's process stopped: within its forecast's 30 ms


def recording(client: object, recorder_log: Path, timeout: float) -> bool:
    """Whether the recorder subscribed to each of its topics within ``timeout`` [s] (it does
    once its graph shows a publisher; under load DDS discovers one process seconds after
    another: 3 s between two topics' starts in one bag)."""
    wanted = [f"recording /{topic} (" for topic in RECORDED_TOPICS]
    deadline = time.monotonic() + timeout
    while not all(line in recorder_log.read_text() for line in wanted):
        if time.monotonic() > deadline:
            return False
        client.spin_for(0.1)
    return True


def recorded_together(bag: Path, topics: tuple[str, ...]) -> tuple[Counter, str]:
    """Each topic's messages in the bag from the first log time all have a message by, and
    what each topic's start was: the samples and the commands the loop gave over one span
    (the recorder starts each topic when it discovers its publisher)."""
    times: dict[str, list[int]] = {topic: [] for topic in topics}
    for topic, _, log_time_ns, _ in read_bag(bag, topics):
        times[topic].append(log_time_ns)
    firsts = {topic: stamps[0] for topic, stamps in times.items() if stamps}
    start = max(firsts.values()) if len(firsts) == len(topics) else 2**63
    starts = ", ".join(f"{topic} from {1e-9 * (first - min(firsts.values())):.2f} s"
                       for topic, first in firsts.items())
    return Counter({topic: sum(t >= start for t in stamps)
                    for topic, stamps in times.items()}), starts


def plant_counts(diagnostics: object, client: object) -> dict[str, int]:
    """The counters of the plant's next report, by name (``x.stale``, ...)."""
    return {key: int(value) for key, value in diagnostics.fresh(client, "/plant").items()
            if value.isdigit()}


class StateLog:
    """controller_state's error by joint (its frame_id), with its stamps [ns]."""

    def __init__(self, client: object) -> None:
        from sensor_msgs.msg import JointState

        self.rows: dict[str, list[tuple[int, float]]] = {}
        self.subscription = client.node.create_subscription(
            JointState, "controller_state", self._receive, 1000, raw=True)

    def _receive(self, data: bytes) -> None:
        from piezo_control.bags import cdr
        from piezo_control.params.interface import STATE_FIELDS

        stamp_ns, _, positions = cdr.parse_joint_state(data)
        length = int.from_bytes(data[12:16], "little")  # header.frame_id after the stamp
        joint = data[16:15 + length].decode()
        self.rows.setdefault(joint, []).append((stamp_ns, positions[STATE_FIELDS.index("error")]))

    def take(self) -> dict[str, tuple[np.ndarray, np.ndarray]]:
        """By joint: (stamps [ns], errors [m]) since the last take."""
        rows, self.rows = self.rows, {}
        return {joint: (np.array([r[0] for r in values], dtype=np.int64),
                        np.array([r[1] for r in values])) for joint, values in rows.items()}


def test_an_xy_loop_follows_a_raster_then_a_spiral_switched_live(
        ros_env, ros_client, tmp_path) -> None:
    from std_msgs.msg import Float64MultiArray
    from test_ros_faults import Diagnostics

    from piezo_control.ros.processes import start_node, stop

    params = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
    scan = [arg for name, value in SCAN.items() for arg in ("-p", f"{name}:={value!r}")]
    nodes = {"plant": [*params, "-p", "preset:=px300_xy", *XY],
             "reference_generator": [*params, *XY, *scan],
             "controller": [*params, *XY, *PI_LOOP,
                            "-p", "coupling:=[1.0, 0.00987, 0.02007, 1.0]"]}
    bag = tmp_path / "raster_bag"  # the raster as the recorder has it, by default
    recorder = start_node("recorder", ["-p", f"output:={bag}", "-p", RECORDED], ros_env,
                          tmp_path / "recorder.log")
    processes = [start_node(name, args, ros_env, tmp_path / f"{name}.log")
                 for name, args in nodes.items()]
    log = TopicLog(ros_client, "displacement")
    states = StateLog(ros_client)
    commands: list[tuple[float, ...]] = []
    command_log = ros_client.node.create_subscription(
        Float64MultiArray, "voltage_commands", lambda m: commands.append(tuple(m.data)), 1000)
    diagnostics = Diagnostics(ros_client)
    try:
        assert ros_client.spin_until(lambda: len(log.rows) > 500, STARTUP_TIMEOUT), "\n".join(
            p.read_text() for p in tmp_path.glob("*.log"))
        assert recording(ros_client, tmp_path / "recorder.log", STARTUP_TIMEOUT), (
            tmp_path / "recorder.log").read_text()
        ros_client.spin_for(1.0)  # the start ramp
        log.take()
        states.take()
        ros_client.spin_for(2.0)  # a frame of the raster
        raster_stamps, raster = log.take()
        raster_errors = states.take()
        recorder_code = stop(recorder)
        ros_client.set_or_raise("/reference_generator", {"waveform": "spiral"})
        ros_client.spin_for(0.5)
        log.take()
        start = time.monotonic()
        before = plant_counts(diagnostics, ros_client)
        controller = processes[list(nodes).index("controller")]
        controller.send_signal(signal.SIGSTOP)  # as a host's stall
        time.sleep(STALL)
        controller.send_signal(signal.SIGCONT)
        after = plant_counts(diagnostics, ros_client)
        ros_client.spin_for(max(2.0 - (time.monotonic() - start), 0.0))  # a frame of the spiral
        _, spiral = log.take()
        assert log.names == ["x", "y"] and commands and all(len(c) == 2 for c in commands)
        x, y = raster["x"], raster["y"]
        print(f"\nraster: x {1e6 * x.min():.1f}..{1e6 * x.max():.1f} um, y {1e6 * y.min():.1f}.."
              f"{1e6 * y.max():.1f} um; spiral: radius up to"
              f" {1e6 * np.hypot(spiral['x'], spiral['y']).max():.1f} um")
        # each joint follows its own axis of each scan (within it: below, out of the stalls)
        assert 1.8 * AMPLITUDE < np.ptp(x)  # each line's trace and retrace
        assert 1.5 * AMPLITUDE < np.ptp(y)  # the lines stepped over a frame
        radius = np.hypot(spiral["x"], spiral["y"])
        assert 0.6 * AMPLITUDE < radius.max() < 1.5 * AMPLITUDE  # the diameter is 2 AMPLITUDE
        assert radius.min() < 0.5 * AMPLITUDE  # back to the centre
        # a controller_state a joint a sample (most of them reach this process: it is not
        # real time); each joint tracks, the plant's stalls left out
        assert sorted(raster_errors) == ["x", "y"]
        both = set(raster_errors["x"][0]) & set(raster_errors["y"][0])  # one sample, two states
        assert all(len(both) > 0.95 * stamps.size > 100 for stamps, _ in raster_errors.values())
        stalled = after_plant_stalls(raster_stamps)
        stalled_ms = np.round(1e3 * raster_stamps[stalled])
        rms = {}
        for joint, (stamps, errors) in raster_errors.items():
            kept = ~np.isin(np.round((stamps - log.origin_ns) * 1e-6), stalled_ms)
            rms[joint] = float(np.sqrt(np.mean(errors[kept] ** 2))) if kept.any() else np.nan
        print(f"RMS errors over the raster's frame, {np.mean(~stalled):.0%} of it out of the"
              f" plant's stalls: {', '.join(f'{j} {1e9 * v:.0f} nm' for j, v in rms.items())}")
    finally:
        ros_client.node.destroy_subscription(diagnostics.subscription)
        ros_client.node.destroy_subscription(command_log)
        ros_client.node.destroy_subscription(log.subscription)
        ros_client.node.destroy_subscription(states.subscription)
        codes = stop_all([recorder, *processes])
    assert codes == [0, 0, 0, 0] and recorder_code == 0
    # through the stall each axis stepped on the commands the controller forecast for it
    delta = {key: after[key] - before[key] for key in after}
    print(f"controller stopped {1e3 * STALL:.0f} ms: " + ", ".join(
        f"{joint} {delta[f'{joint}.stale']} stale steps, {delta[f'{joint}.forecast_steps']} on"
        " its forecast" for joint in ("x", "y")))
    for joint in ("x", "y"):
        assert 10 <= delta[f"{joint}.forecast_steps"] <= delta[f"{joint}.stale"]
        assert after[f"{joint}.dropped_forecasts"] == 0
    # the learning took the generator's frames (learning_period 0 in the demo's file; PI's
    # learning is none here, the period is followed all the same)
    controller_log = (tmp_path / "controller.log").read_text()
    assert "raster of 4 lines at 2 Hz, a frame of 2 s" in controller_log
    assert "spiral of 4 lines at 2 Hz, a frame of 2 s" in controller_log
    # piezo analyze --scan on the recorded bag: the commands in it, each joint tracking
    counts, starts = recorded_together(bag, ("/displacement", "/voltage_commands"))
    print(f"recorded over one span: {dict(counts)} ({starts})")
    # (a controller that falls behind under load drops samples: 78 % of them answered at 11)
    assert counts["/voltage_commands"] > 0.5 * counts["/displacement"] > 250, (counts, starts)
    out = tmp_path / "analysis"
    assert cli.main(["analyze", "--scan", "raster", "--scan-rate", "2", "--scan-lines", "4",
                     "--out", str(out), str(bag)]) == 0
    recorded = json.loads((out / "scan.json").read_text())["raster_bag"]
    print(f"the recorded raster: {recorded}")
    assert all(np.isfinite(value) for value in recorded.values())
    # each joint's tracking, where the plant ran (a machine that stalls it over most of the
    # frame leaves nothing to measure: said, not passed)
    if np.mean(~stalled) < 0.5:
        pytest.skip(f"the plant stalled over {np.mean(stalled):.0%} of the raster's frame: the"
                    " machine's load, not the loop, would be measured")
    # each joint within its axis of the raster where the plant ran (after a stall the stage
    # swings to meet a reference that moved on: 56 um on x's 40 um at a load average of 7)
    assert np.ptp(x[~stalled]) < 2.5 * AMPLITUDE and np.ptp(y[~stalled]) < 2.5 * AMPLITUDE
    assert all(value < RASTER_RMS_SHARE * 2 * AMPLITUDE for value in rms.values()), rms
    assert all(recorded[f"{joint}_rms_nm"] < 1e9 * RECORDED_RMS_SHARE * 2 * AMPLITUDE
               for joint in ("x", "y"))
