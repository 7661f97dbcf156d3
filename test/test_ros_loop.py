"""One axis over real DDS: plant, reference_generator and controller in three processes.

The tests share one running system (starting it costs seconds) and run in file order; each puts
back what it changed. Gains and reference are those of config/px300_demo.yaml (1 Hz, +/-50 um),
the controller started as plain PI (PI_LOOP) and switched to the adaptive law by a test.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from ros_helpers import (
    PI_LOOP,
    ROOT,
    TopicLog,
    after_plant_stalls,
    demo_params,
    start_axis,
    stop_all,
    wait_for_loop,
)

CONTROLLER = "/controller"
SETTLE = 1.0  # [s] discarded at the start of a tracking window
# Offline (analysis.simulation: the demo plant and reference, these gains and modes, 5 s, the
# controller's error from 1 s on) the RMS errors are 3.57 um (PI) and 1.39 um (adaptive); the
# bounds, about 2 x those, leave room for the late commands of a loaded machine.
RMS_BOUND = {"pi": 7.5e-6, "adaptive": 3.0e-6}  # [m]


@dataclass
class System:
    client: object
    state: TopicLog
    processes: list[subprocess.Popen]


@pytest.fixture(scope="module")
def system(ros_env: dict[str, str], ros_client: object,
           tmp_path_factory: pytest.TempPathFactory) -> Iterator[System]:
    log_dir = tmp_path_factory.mktemp("loop_logs")
    state = TopicLog(ros_client, "/controller_state")
    processes = start_axis("", ros_env, log_dir, {"controller": PI_LOOP})
    try:
        wait_for_loop(ros_client, state, processes, log_dir)
        yield System(ros_client, state, processes)
    finally:
        codes = stop_all(processes)
        ros_client.node.destroy_subscription(state.subscription)
    assert codes == [0, 0, 0], "nodes must exit cleanly on SIGINT"


def record(system: System, seconds: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """controller_state over ``seconds`` of the loop's stamps (TopicLog.span)."""
    return system.state.span(system.client, seconds)


def settled_rms(stamps: np.ndarray, state: dict[str, np.ndarray]) -> float:
    keep = (stamps >= stamps[0] + SETTLE) & ~after_plant_stalls(stamps)
    assert keep.sum() > 100, "the plant skipped ticks throughout: the machine had no CPU for it"
    return float(np.sqrt(np.mean(state["error"][keep] ** 2)))


def get(system: System, *names: str) -> dict[str, object]:
    return system.client.get_parameters(CONTROLLER, list(names))


def test_rate_and_pi_tracking(system: System, topic_log) -> None:
    displacement = topic_log("/displacement")
    # Count only once the new subscription is matched (discovery can take a second).
    assert system.client.spin_until(lambda: len(displacement.rows) > 50, 10.0)
    displacement.take()
    stamps, state = record(system, 3.0)
    received, _ = displacement.take()
    print(f"\nreceived in 3 s: {received.size} displacement, {stamps.size} controller_state")
    span = received[-1] - received[0]
    rate = (received.size - 1) / span
    steps = np.diff(received) / 1e-3
    print(f"displacement: {rate:.1f} Hz of stamps; {np.sum(steps > 1.5)} gaps (longest"
          f" {steps.max():.0f} ms) in what this process received")
    # Stamps are the nominal sampling instants k * period, whatever the wake-up jitter: on the
    # 1 ms grid, strictly increasing, each delivered once. How many reach this process in a wall
    # second is the loaded machine's (printed; `piezo bench loop` measures it).
    assert np.allclose(steps, np.round(steps), rtol=0.0, atol=1e-6) and steps.min() > 0.5
    assert received.size <= round(span / 1e-3) + 1
    assert np.all(state["adaptive"] == 0.0)
    rms = settled_rms(stamps, state)
    print(f"PI tracking, sine +/-50 um 1 Hz: RMS error {1e6 * rms:.3f} um")
    assert rms < RMS_BOUND["pi"]


def test_gain_change_takes_effect_between_samples(system: System) -> None:
    before = get(system, "kp", "ki")
    # With kp = ki = 0 the PI output is its frozen integrator: every command from the next
    # sample on is one constant value, which no other gain would give.
    assert system.client.set_parameters(CONTROLLER, {"kp": 0.0, "ki": 0.0},
                                        atomically=True) == [(True, "")]
    stamps, state = record(system, 0.3)
    assert np.ptp(state["command"]) == 0.0
    assert np.ptp(state["integrator"]) == 0.0
    system.client.set_or_raise(CONTROLLER, before)
    _, state = record(system, 0.3)
    assert np.ptp(state["command"]) > 0.0
    assert get(system, "kp", "ki") == before


@pytest.mark.parametrize(("changes", "reason"), [
    ({"kp": "fast"}, "type"),
    ({"ki": math.nan}, "range"),
    ({"kp": -1.0}, "range"),
    ({"ki": math.inf}, "range"),
    ({"beta_0": -1e3}, "range"),  # a negative adaptation rate would unlearn
    ({"k1": 0.0}, "range"),
    ({"mode": "pid"}, "must be one of"),
    ({"voltage_max": 5.0}, "read-only"),
    ({"voltage_max": 100.0}, "read-only"),  # widening the limits at run time
    ({"voltage_min": -100.0}, "read-only"),
    ({"displacement_timeout": 10.0}, "read-only"),
    ({"period": 0.002}, "read-only"),
    ({"no_such_gain": 1.0}, "undeclared"),
])
def test_invalid_value_refused_and_nothing_changes(system: System, changes: dict,
                                                   reason: str) -> None:
    names = ["kp", "ki", "mode", "voltage_min", "voltage_max", "period", "beta_0", "k1"]
    before = get(system, *names)
    [(successful, text)] = system.client.set_parameters(CONTROLLER, changes)
    assert not successful
    assert reason in text.lower()
    assert get(system, *names) == before


def test_atomic_set_with_one_bad_value_changes_none(system: System) -> None:
    before = get(system, "kp", "ki", "k1")
    bad = {"kp": 2.0 * float(before["kp"]), "k1": 50.0, "ki": -1.0}
    [(successful, reason)] = system.client.set_parameters(CONTROLLER, bad, atomically=True)
    assert not successful and reason
    assert get(system, "kp", "ki", "k1") == before
    _, state = record(system, 0.2)
    assert np.all(np.isfinite(state["command"]))  # the loop ran on over the record's 0.2 s


def test_malformed_input_is_dropped_and_nodes_survive(system: System) -> None:
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    node = system.client.node
    displacement = node.create_publisher(JointState, "/displacement", 10)
    reference = node.create_publisher(JointTrajectory, "/reference", 10)
    command = node.create_publisher(Float64, "/voltage_command", 10)
    system.client.spin_for(0.5)  # discovery of the new publishers
    for msg in (JointState(name=["stage"], position=[math.nan]), JointState(name=["stage"]),
                JointState(name=["other"], position=[1e-3]),
                JointState(name=["stage"], position=[1e-3])):  # stamp 0: out of order
        displacement.publish(msg)
    for point in (JointTrajectoryPoint(positions=[math.nan]), JointTrajectoryPoint()):
        reference.publish(JointTrajectory(joint_names=["stage"], points=[point]))
    reference.publish(JointTrajectory(joint_names=["stage"]))
    command.publish(Float64(data=math.inf))
    _, state = record(system, 1.5)
    for publisher in (displacement, reference, command):
        node.destroy_publisher(publisher)
    assert all(p.poll() is None for p in system.processes)  # and the loop ran on for 1.5 s
    assert np.all(np.isfinite(state["command"]))
    assert np.max(np.abs(state["error"])) < 25e-6  # PI still tracks: 0 V would give 50 um


def test_reference_generator_refuses_bad_values_and_keeps_publishing(system: System) -> None:
    node = "/reference_generator"
    names = ["waveform", "amplitude", "frequency"]
    before = system.client.get_parameters(node, names)
    for changes, reason in (({"waveform": "sawtooth"}, "must be one of"),
                            ({"amplitude": math.inf}, "range"),
                            ({"frequency": -1.0}, "range"),
                            ({"rate": 10.0}, "read-only")):
        [(successful, text)] = system.client.set_parameters(node, changes)
        assert not successful and reason in text.lower(), (changes, text)
    [(successful, _)] = system.client.set_parameters(
        node, {"amplitude": 10e-6, "waveform": "sawtooth"}, atomically=True)
    assert not successful
    assert system.client.get_parameters(node, names) == before
    _, state = record(system, 0.5)
    # still the +/-50 um 1 Hz sine: half a period of it spans at least its amplitude
    assert np.ptp(state["reference"]) > 45e-6


def test_limits_are_never_widened_at_run_time(system: System) -> None:
    """An unreachable reference saturates the output at exactly the launch limits (+/-7.5 V),
    after every attempt to widen them was refused (single, atomic, with a valid gain)."""
    client = system.client
    for values in ({"voltage_max": 10.0}, {"voltage_min": -10.0, "voltage_max": 10.0},
                   {"kp": 20000.0, "voltage_max": 10.0}):
        assert not client.set_parameters(CONTROLLER, values, atomically=True)[0][0]
    client.set_or_raise("/reference_generator", {"amplitude": 1e-3})  # +/-1 mm: unreachable
    try:
        _, state = record(system, 1.0)
    finally:
        client.set_or_raise("/reference_generator", {"amplitude": 50e-6})
    client.spin_for(1.0)  # settle again on the sine
    assert state["command"].max() == 7.5 and state["command"].min() == -7.5
    assert client.get_parameters(CONTROLLER, ["voltage_min", "voltage_max"]) == {
        "voltage_min": -7.5, "voltage_max": 7.5}


def test_mode_switch_is_bumpless_and_adaptive_tracks(system: System) -> None:
    try:  # back to PI whatever fails: the tests after it start from PI
        system.client.set_or_raise(CONTROLLER, {"mode": "pi"})
        system.client.spin_for(1.0)
        system.state.take()
        system.client.spin_for(0.5)
        system.client.set_or_raise(CONTROLLER, {"mode": "adaptive"})
        system.client.spin_for(0.5)
        stamps, state = system.state.take()
        switch = int(np.argmax(state["adaptive"] == 1.0))
        assert switch > 0, "the switch happened inside the window"
        steps = np.abs(np.diff(state["command"]))
        jump = steps[switch - 1]

        # Rows this busy process missed, or plant ticks skipped, put a gap of several periods
        # across the switch: the step across it is then at most that many usual steps.
        gap = max(1, round((stamps[switch] - stamps[switch - 1]) / 1e-3))
        # Bumpless: the step across the switch is one of the usual steps of the two laws, no
        # larger than the largest of them. (The adaptive law's own steps are large and
        # noise-driven: its sgn(x2) term follows the noise of the velocity estimate, so a
        # percentile of them is exceeded now and then by the switch's step as by any other.)
        before, after = (float(part.max()) for part in (steps[:switch - 1], steps[switch:]))
        print(f"\nmode switch: command step {1e3 * jump:.1f} mV across it ({gap} periods);"
              f" largest usual step {1e3 * before:.1f} mV before (PI), {1e3 * after:.1f} mV"
              " after (adaptive)")
        assert jump <= gap * max(before, after)
        stamps, state = record(system, 3.0)
        assert np.all(state["adaptive"] == 1.0)
        rms = settled_rms(stamps, state)
        print(f"adaptive tracking, sine +/-50 um 1 Hz: RMS error {1e6 * rms:.3f} um")
        assert rms < RMS_BOUND["adaptive"]
    finally:
        system.client.set_or_raise(CONTROLLER, {"mode": "pi"})


def test_cli_param_set_and_get(system: System, ros_env: dict[str, str]) -> None:
    def piezo(*args: str) -> subprocess.CompletedProcess:
        return subprocess.run([sys.executable, "-m", "piezo_control.cli", "param", *args],
                              capture_output=True, text=True, env=ros_env, timeout=60,
                              cwd=Path(ROOT))

    kp = float(demo_params()["controller"]["kp"])
    result = piezo("set", CONTROLLER, "kp", "1.5e4")
    assert (result.returncode, result.stdout.strip()) == (0, "Set parameter successful")
    result = piezo("get", CONTROLLER, "kp")
    assert result.stdout.strip() == "Double value is: 15000.0"
    result = piezo("set", CONTROLLER, "voltage_max", "1.0")
    assert result.returncode == 1
    assert result.stderr.startswith("Setting parameter failed: ")
    result = piezo("set", CONTROLLER, "waveform", "sine")  # the generator's, not the controller's
    assert result.returncode == 1 and result.stderr.strip() == (
        f"Setting parameter failed: {CONTROLLER} has no parameter waveform"
        f" (`piezo param list {CONTROLLER}` lists them)")
    # the parameter's own type, not YAML's: an integer for a double, a bare off for a string
    assert piezo("set", CONTROLLER, "kp", "15001").returncode == 0
    assert get(system, "kp") == {"kp": 15001.0}
    result = piezo("set", CONTROLLER, "learning", "off")
    assert result.returncode == 1 and "learning must be one of none, repetitive" in result.stderr
    assert piezo("set", CONTROLLER, "kp", str(kp)).returncode == 0
    assert get(system, "kp") == {"kp": kp}


def shared_memory_ports(pid: int) -> set[str]:
    """The Fast DDS shared-memory ports a process has mapped: each is a lock any writer on the
    machine takes (transport.use_own_transport)."""
    maps = Path(f"/proc/{pid}/maps").read_text().splitlines()
    return {line.rsplit("/", 1)[-1] for line in maps if "/dev/shm/fastrtps_port" in line}


def test_nodes_share_no_memory_port_with_other_processes(system: System) -> None:
    # This process is a tool with Fast DDS's default transports: it maps its own port, so the
    # check sees ports where there are some.
    assert shared_memory_ports(os.getpid())
    for process in system.processes:
        assert shared_memory_ports(process.pid) == set(), process.args
    stamps, _ = record(system, 1.0)
    # and the loop runs over UDP: samples come, one a period (how many a wall second is the
    # loaded machine's: `piezo bench loop`)
    steps = np.diff(stamps) / 1e-3
    assert stamps.size > 1 and np.allclose(steps, np.round(steps), rtol=0.0, atol=1e-6)
    assert steps.min() > 0.5


def test_reset_services(system: System) -> None:
    # Last: it restarts the stage under the running loop. What the resets put back: the
    # estimates the adaptive test moved (PI leaves them where they are) and the plant's count
    # of steps since its start.
    from diagnostic_msgs.msg import DiagnosticArray

    plant_steps: list[int] = []  # "steps" of each /plant status on /diagnostics, in order

    def on_diagnostics(msg: DiagnosticArray) -> None:
        plant_steps.extend(int({v.key: v.value for v in status.values}["steps"])
                           for status in msg.status if status.name == "/plant")

    diagnostics = system.client.node.create_subscription(DiagnosticArray, "/diagnostics",
                                                         on_diagnostics, 10)
    system.client.set_or_raise(CONTROLLER, {"mode": "pi"})  # PI leaves the estimates as reset
    controller = demo_params()["controller"]
    initial = {f"{name}_hat": float(controller[f"{name}_initial"])
               for name in ("ke", "theta0", "theta1", "theta2", "theta3")}
    try:
        assert system.client.spin_until(lambda: bool(plant_steps), 10.0)
        _, before = record(system, 0.5)
        assert any(np.any(before[name] != value) for name, value in initial.items())
        assert plant_steps[-1] > 5000  # the loop has run for more than 5 s
        assert "reset" in system.client.trigger("/controller/reset")
        assert "rest" in system.client.trigger("/plant/reset")
        stamps, state = record(system, 2.0)
    finally:
        system.client.node.destroy_subscription(diagnostics)
    last = stamps >= stamps[-1] - 1.0  # rows sent before the reset may still come first
    for name, value in initial.items():
        assert np.all(state[name][last] == value), name
    assert plant_steps[-1] < 3000  # steps counted from the reset: at most 2 s at 1 kHz
    assert np.all(np.isfinite(state["command"]))
    assert settled_rms(stamps, state) < RMS_BOUND["pi"]
