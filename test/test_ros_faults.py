"""Faults injected for real into one running axis (plant, reference_generator, controller in three
processes over DDS): a rogue publisher of malformed messages, a parameter storm, kill -9 of the
controller and of the plant, then their restart. The health counts are read from /diagnostics.

The reference is a constant 50 um, so "holding 50 um" and "back to 0 V" are plain to see. The
tests share the system and run in file order; each leaves it tracking again.
"""

from __future__ import annotations

import math
import signal
import subprocess
import time
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pytest
from ros_helpers import (
    PI_LOOP,
    ROOT,
    STARTUP_TIMEOUT,
    TopicLog,
    start_axis,
    stop_all,
    wait_for_loop,
)

from piezo_control.bags import cdr
from piezo_control.ros.executor import MAX_LAG

HOLD = 50e-6  # [m] the constant reference
# These tests time real processes over DDS on two cores shared with other work. A plant that
# gets no CPU for a while skips the ticks it missed (its DeadlineLoop), and its stage does not
# move meanwhile: times the claims are about are counted in the plant's samples (PERIOD each),
# which a stall neither adds to nor takes from; wall-clock figures are printed beside them.
PERIOD = 1e-3  # [s] the plant's sample period (rate 1 kHz)
LIMIT = 7.5  # [V] the demo's voltage limits
TIMEOUT = 0.1  # [s] displacement_timeout and command_timeout (the defaults)
NODES = ("plant", "reference_generator", "controller")
# The storm's target is at most 0.5 % of the plant's steps without a fresh command, on a quiet
# machine with an outside subscriber and a recorder: `piezo bench storm` measures it. Here the
# test's own process sends the sets and takes four 1 kHz topics in Python on the same two CPUs,
# and the share it sees is the machine's of the moment: the test prints it and asserts what is
# deterministic (every set answered and accepted, none torn, the loop answering to the end).
QUIET_REPORTS = 3  # [s] of the plant's 1 Hz reports without the storm
ANSWERS_TIMEOUT = 30.0  # [s] after the last set, for the answers still on their way
# The storm test reads PI's gains back from controller_state: the controller runs PI.
EXTRA = {"reference_generator": ["-p", "waveform:=constant", "-p", f"offset:={HOLD}"],
         "controller": PI_LOOP}


class Diagnostics:
    """The latest DiagnosticStatus per node name, and how many arrived."""

    def __init__(self, client: object) -> None:
        from diagnostic_msgs.msg import DiagnosticArray

        self.latest: dict[str, object] = {}
        self.count: dict[str, int] = {}
        self.subscription = client.node.create_subscription(
            DiagnosticArray, "/diagnostics", self._receive, 100)

    def _receive(self, msg: object) -> None:
        for status in msg.status:
            self.latest[status.name] = status
            self.count[status.name] = self.count.get(status.name, 0) + 1

    def values(self, node: str) -> dict[str, str]:
        return {kv.key: kv.value for kv in self.latest[node].values}

    def level(self, node: str) -> int:
        return ord(self.latest[node].level)

    def fresh(self, client: object, node: str) -> dict[str, str]:
        """The values of the next status of ``node`` to arrive (published about 1 Hz)."""
        before = self.count.get(node, 0)
        assert client.spin_until(lambda: self.count.get(node, 0) > before, 3.0), node
        return self.values(node)


class CommandLog:
    """Every voltage_command with its wall-clock arrival time (raw, as TopicLog)."""

    def __init__(self, client: object) -> None:
        from std_msgs.msg import Float64

        self.rows: list[tuple[float, float]] = []
        self.subscription = client.node.create_subscription(
            Float64, "/voltage_command", self._receive, 1000, raw=True)

    def _receive(self, data: bytes) -> None:
        try:
            self.rows.append((time.time(), cdr.parse_float64(data)))
        except cdr.CdrError:
            pass

    def take(self) -> np.ndarray:
        rows, self.rows = self.rows, []
        return np.array(rows, dtype=float).reshape(-1, 2)


@dataclass
class System:
    client: object
    env: dict[str, str]
    log_dir: Path
    processes: list[subprocess.Popen]
    state: TopicLog
    displacement: TopicLog
    diagnostics: Diagnostics
    commands: CommandLog
    last_displacement: bytes = b""  # the latest displacement of the plant, serialized

    def keep(self, data: bytes) -> None:
        self.last_displacement = data

    def restart(self, name: str) -> None:
        from piezo_control.ros.processes import start_node

        ros_args = ["--params-file", str(ROOT / "config" / "px300_demo.yaml"), *EXTRA.get(name, ())]
        index = NODES.index(name)
        log = self.log_dir / f"restart_{name}.log"
        self.processes[index] = start_node(name, ros_args, self.env, log)

    def kill(self, name: str) -> float:
        """SIGKILL the node; the wall time of the kill."""
        process = self.processes[NODES.index(name)]
        killed = time.time()
        process.send_signal(signal.SIGKILL)
        process.wait()
        return killed


@pytest.fixture(scope="module")
def system(ros_env: dict[str, str], ros_client: object,
           tmp_path_factory: pytest.TempPathFactory) -> Iterator[System]:
    from sensor_msgs.msg import JointState

    log_dir = tmp_path_factory.mktemp("fault_logs")
    node = ros_client.node
    sys_ = System(ros_client, ros_env, log_dir, [], TopicLog(ros_client, "/controller_state"),
                  TopicLog(ros_client, "/displacement"), Diagnostics(ros_client),
                  CommandLog(ros_client))
    raw = node.create_subscription(JointState, "/displacement", sys_.keep, 10, raw=True)
    sys_.processes = start_axis("", ros_env, log_dir, EXTRA)
    try:
        wait_for_loop(ros_client, sys_.state, sys_.processes, log_dir)
        ros_client.spin_for(1.0)  # settle on 50 um
        yield sys_
    finally:
        codes = stop_all(sys_.processes)
        for subscription in (sys_.state.subscription, sys_.displacement.subscription,
                             sys_.diagnostics.subscription, sys_.commands.subscription, raw):
            node.destroy_subscription(subscription)
    # Exit on SIGINT, or our SIGKILL after 10 s: a node whose DDS writers wait on this busy test
    # process's readers at shutdown may take that long. Any other code is a crash.
    assert set(codes) <= {0, -9}, f"nodes crashed: exit codes {codes}"


def record(system: System, seconds: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
    """controller_state over ``seconds`` of the loop's stamps (TopicLog.span)."""
    return system.state.span(system.client, seconds)


def plant_time(stamps: np.ndarray) -> float:
    """[s] of plant time from the first of these sample stamps to the last: their span less
    the ticks the plant skipped (a gap of over MAX_LAG periods), in which its stage stood still."""
    gaps = np.round(np.diff(stamps) / PERIOD)
    return float(np.sum(np.where(gaps > MAX_LAG, 1.0, gaps))) * PERIOD


def counts(values: dict[str, str]) -> dict[str, int]:
    return {key: int(value) for key, value in values.items() if value.isdigit()}


def test_rogue_messages_are_dropped_counted_and_reported(system: System) -> None:
    from sensor_msgs.msg import JointState
    from std_msgs.msg import Float64
    from trajectory_msgs.msg import JointTrajectory, JointTrajectoryPoint

    client, diag = system.client, system.diagnostics
    before = {name: counts(diag.fresh(client, f"/{name}")) for name in ("controller", "plant")}
    node = client.node
    displacement = node.create_publisher(JointState, "/displacement", 10)
    reference = node.create_publisher(JointTrajectory, "/reference", 10)
    command = node.create_publisher(Float64, "/voltage_command", 10)
    forecast = node.create_publisher(JointTrajectory, "/voltage_command_forecast", 10)
    client.spin_for(0.5)  # discovery of the rogue publishers
    system.commands.take()
    bad_displacement = {  # each three times: one of them gets through an overrun queue
        "dropped_non_finite": [JointState(name=["stage"], position=[v])
                               for v in (math.nan, math.inf, -math.inf)] * 3,
        "dropped_empty": [JointState(name=["stage"])] * 3,
        "dropped_wrong_joint": [JointState(name=["x"], position=[1e-5]), JointState()] * 3,
        # Raw bytes no JointState reads: cut short after the stamp, and no CDR at all.
        "dropped_malformed": [b"\x00\x01\x00\x00\x01\x00\x00\x00", b"garbage!"] * 3,
    }
    malformed = [b"\x00\x01\x00\x00\x01", b"garbage!"]  # to the reference and the plant
    def send(publisher: object, msg: object) -> None:
        publisher.publish(msg)
        client.spin_for(0.02)  # paced: the test is of the checks, not of queue overflow

    for messages in bad_displacement.values():
        for msg in messages:
            send(displacement, msg)
    stale = [JointState(name=["stage"], position=[1e-5])]  # stamp 0: long before the plant's
    replayed = system.last_displacement  # a real sample again: duplicate or out of order
    for msg in (*stale, replayed, replayed):
        send(displacement, msg)
    bad_points = [JointTrajectoryPoint(positions=[math.nan]),
                  JointTrajectoryPoint(positions=[1e-5], velocities=[math.inf]),
                  JointTrajectoryPoint(positions=[1e-5], accelerations=[math.nan]),
                  JointTrajectoryPoint()]
    for point in bad_points:
        send(reference, JointTrajectory(joint_names=["stage"], points=[point]))
    send(reference, JointTrajectory(joint_names=["stage"]))
    send(reference, JointTrajectory(joint_names=["x"], points=[JointTrajectoryPoint(
        positions=[1e-5])]))
    for data in malformed:
        send(reference, data)
    for value in (math.nan, math.inf, -math.inf):
        send(command, Float64(data=value))
    for data in malformed:
        send(command, data)
    # a forecast for a sample the plant has not taken yet (kept, it would shut out the real ones)
    future = JointTrajectory(joint_names=["stage"], points=[JointTrajectoryPoint(effort=[7.0])])
    future.header.stamp.sec = 2**31 - 1
    for data in (*malformed, future):
        send(forecast, data)
    _, state = record(system, 1.5)
    after = {name: counts(diag.fresh(client, f"/{name}")) for name in ("controller", "plant")}
    doubled = diag.latest["/controller"]  # while this process publishes on its inputs too
    for publisher in (displacement, reference, command, forecast):
        node.destroy_publisher(publisher)

    assert all(p.poll() is None for p in system.processes), "no node crashed"
    delta = {name: {key: after[name][key] - before[name].get(key, 0) for key in after[name]}
             for name in after}
    print(f"\ncounted by the controller: {delta['controller']}\nby the plant: {delta['plant']}")
    # Each kind is counted, never more than sent. (Fewer may arrive: the nodes' subscriptions
    # keep the last 10 messages, which a busy 2-core machine can overrun at 1 kHz.)
    controller = delta["controller"]
    sent = {**{key: len(messages) for key, messages in bad_displacement.items()},
            "dropped_reference": len(bad_points) + 2 + len(malformed)}
    for key, n in sent.items():
        assert 1 <= controller[key] <= n, key
    assert 1 <= controller["dropped_out_of_order_stamp"] + controller[
        "dropped_duplicate_stamp"] <= 3
    assert 1 <= delta["plant"]["dropped_commands"] <= 3 + len(malformed)
    assert 1 <= delta["plant"]["dropped_forecasts"] <= 1 + len(malformed)
    commands = system.commands.take()[:, 1]
    finite = np.isfinite(commands)
    assert np.sum(~finite) == 3  # only the rogue ones this process sent (it hears itself)
    assert np.sum(finite) > 100 and np.all(np.abs(commands[finite]) <= LIMIT)
    # never disturbed: the controller answered over 1.5 s of samples (record), tracking
    assert np.max(np.abs(state["error"])) < 2e-6
    # a second publisher of its inputs is an ERROR while it lasts (said by name), then OK again
    assert ord(doubled.level) == 2 and "2 publishers of displacement" in doubled.message
    diag.fresh(client, "/controller")
    diag.fresh(client, "/controller")  # a whole report period after the rogue publishers went
    assert diag.level("/controller") == 0 and diag.count["/controller"] >= 3  # OK, about 1 Hz


def test_a_stalled_controller_is_stepped_through_on_its_forecast(system: System) -> None:
    """The controller's process stopped for 30 ms (SIGSTOP, as a host's stall): the plant
    steps on the commands the controller predicted for those samples (eq. (P1)), counts them
    in forecast_steps, and the stage holds."""
    client, diag = system.client, system.diagnostics
    before = counts(diag.fresh(client, "/plant"))
    controller = system.processes[NODES.index("controller")]
    controller.send_signal(signal.SIGSTOP)
    time.sleep(0.03)
    controller.send_signal(signal.SIGCONT)
    after = counts(diag.fresh(client, "/plant"))
    stepped, stale = (after[key] - before[key] for key in ("forecast_steps", "stale"))
    print(f"\ncontroller stopped 30 ms: {stale} stale steps, {stepped} on its forecast")
    assert 10 <= stepped <= stale
    assert after["dropped_forecasts"] == before["dropped_forecasts"]
    _, state = record(system, 0.3)
    assert np.max(np.abs(state["error"])) < 2e-6  # holding 50 um


def test_parameter_storm_every_set_answered_none_torn_the_loop_running(system: System) -> None:
    """200 atomic sets a second for 10 s, each a pair (kp, ki = R kp) of several kp. Every set is
    answered and accepted. Every sample's effective gains, recovered from controller_state (kp =
    (command - integrator) / error, ki = its integrator step / (error dt)), must come from one
    pair: ki / kp = R. The loop keeps running through it (its stale share is the benchmark's:
    `piezo bench storm`)."""
    from piezo_control.cli.bench.storm import ParameterStorm

    client, diag = system.client, system.diagnostics
    storm = ParameterStorm(client)
    ratio, kps = storm.ratio, storm.kps
    quiet = counts(diag.fresh(client, "/plant"))
    for _ in range(QUIET_REPORTS):
        plant_before = counts(diag.fresh(client, "/plant"))  # without the storm
    system.state.take()
    start = time.monotonic()
    futures = storm.send(2000, 200.0)
    elapsed = time.monotonic() - start
    # The storm's client keeps every reply (rclpy's parameter QoS, as the services); this
    # process, taking three 1 kHz topics besides, may take them well after the last set.
    client.spin_until(lambda: all(f.done() for f in futures), ANSWERS_TIMEOUT)
    answered = [f.result().result.successful for f in futures if f.done()]
    stamps, state = system.state.take()
    plant_after = counts(diag.fresh(client, "/plant"))
    storm.close()

    command, integrator, error = state["command"], state["integrator"], state["error"]
    usable = (np.abs(command) < LIMIT) & (np.abs(error) > 1e-8)
    kp_eff = (command - integrator) / np.where(usable, error, 1.0)
    consecutive = np.isclose(np.diff(stamps), 1e-3, rtol=0, atol=1e-7) & usable[1:]
    ki_eff = np.diff(integrator) / (np.where(usable[1:], error[1:], 1.0) * np.diff(stamps))
    pairs = consecutive & (np.abs(ki_eff * error[1:] * 1e-3) > 1e-12)
    torn = ~np.isclose(ki_eff[pairs] / kp_eff[1:][pairs], ratio, rtol=1e-4)
    known = np.min(np.abs(kp_eff[usable][:, None] / np.array(kps) - 1.0), axis=1) < 1e-6
    steps = plant_after["steps"] - plant_before["steps"]
    stale = plant_after["stale"] - plant_before["stale"]
    baseline = (plant_before["stale"] - quiet["stale"]) / (plant_before["steps"] - quiet["steps"])
    print(f"\nstorm: {len(futures)} atomic sets in {elapsed:.2f} s, {len(answered)} answered"
          " (all accepted);"
          f" {stamps.size} controller_state received, {np.sum(pairs)} sample pairs checked,"
          f" {np.sum(torn)} torn; plant: {stale} stale of {steps} steps"
          f" ({100 * stale / steps:.3f} %; {100 * baseline:.3f} % in the"
          f" {QUIET_REPORTS} s before)")
    assert len(answered) == len(futures) and all(answered)
    # a set every 5 ms: 200 checked pairs of consecutive samples span many of them (how many
    # pairs this process receives whole is the machine's load)
    assert np.sum(pairs) > 200 and not np.any(torn) and np.all(known)
    # The loop kept running: the controller answered to the end of the storm. (How many of
    # the plant's steps had a fresh command is the machine's load of the moment: printed, and
    # measured by piezo bench storm.)
    assert stamps[-1] - stamps[0] > 9.5


def test_kill_controller_stage_returns_and_restart_tracks_within_200ms(system: System) -> None:
    client, diag = system.client, system.diagnostics
    system.displacement.rows.clear()  # (with the rogue messages of the first test)
    _, state = record(system, 0.3)
    assert np.max(np.abs(state["error"])) < 2e-6  # holding 50 um
    skipped_before = int(diag.fresh(client, "/plant")["skipped_ticks"])
    killed = system.kill("controller")
    client.spin_for(1.0)
    plant = diag.fresh(client, "/plant")
    # A plant starved of the CPU (other work on the machine) skips the ticks it missed, and
    # the stage then leaves late: the count tells such a run from a late watchdog.
    skipped = int(plant["skipped_ticks"]) - skipped_before
    stamps, x = system.displacement.take()
    origin = system.displacement.origin_ns * 1e-9
    after = origin + stamps > killed
    falling = np.flatnonzero(after & (x["stage"] < 0.8 * HOLD))
    returned = (origin + stamps[falling[0]] - killed) if falling.size else math.inf
    first = int(np.argmax(after))  # in plant time: from the first sample after the kill
    left = plant_time(stamps[first:falling[0] + 1]) if falling.size else math.inf
    final = x["stage"][after][-100:]
    print(f"\ncontroller killed: stage leaves 50 um {1e3 * left:.0f} ms of plant time later"
          f" ({1e3 * returned:.0f} ms of wall time, {skipped} plant ticks skipped; plant"
          f" command_timeout {TIMEOUT} s); 1 s later at {1e6 * np.mean(final):.2f} um, lowest"
          f" {1e6 * np.min(x['stage'][after]):.2f} um")
    # the plant's watchdog, not the dead controller, acts
    assert left < TIMEOUT + 0.3
    assert np.max(np.abs(final)) < 3e-6  # at rest near the 0 V position (mid-travel)
    # The step to 0 V rings the stage (170 Hz, lightly damped) about 50 % past its rest:
    # inside the travel of +/-120 um.
    assert np.min(x["stage"][after]) > -40e-6
    assert plant["holding"] == "True" and int(plant["command_timeouts"]) >= 1
    assert diag.level("/plant") == 1  # WARN

    system.state.take()
    skipped_before = int(diag.fresh(client, "/plant")["skipped_ticks"])
    restarted = time.monotonic()
    system.restart("controller")
    # Discovery matches the new controller's two inputs one after the other: the reference
    # came 0-0.4 s after the first displacement in 12 restarts here, over 1 s once in a full
    # run. The claim starts at the first sample that carries the reference, so wait for it.
    def referenced_rows() -> bool:
        column = 1 + system.state.names.index("reference") if system.state.names else 0
        return column > 0 and any(abs(row[column] - HOLD) < 1e-12
                                  for row in system.state.rows[-50:])

    assert client.spin_until(referenced_rows, STARTUP_TIMEOUT)
    linked = time.monotonic() - restarted
    client.spin_for(0.5)
    stamps, state = system.state.take()
    skipped = int(diag.fresh(client, "/plant")["skipped_ticks"]) - skipped_before
    # Until its reference link has matched, a new controller holds the stage where it found
    # it; the clock starts at the first sample that carries the reference.
    referenced = np.flatnonzero(np.abs(state["reference"] - HOLD) < 1e-12)
    assert referenced.size
    stamps = stamps[referenced[0]:]
    state = {name: values[referenced[0]:] for name, values in state.items()}
    tracking = np.flatnonzero(np.abs(state["error"]) < 0.05 * HOLD)
    # In plant time: controller_state has one row per plant sample. The new process's start
    # starves the plant at times (about 0.5 s and 2 s of ticks skipped were seen), during which
    # the wall clock runs on and the stage stands still.
    resumed = plant_time(stamps[:tracking[0] + 1])
    print(f"controller restarted: within 5 % of 50 um {1e3 * resumed:.0f} ms of plant time"
          f" ({tracking[0]} samples received) after its first"
          f" command with the reference ({1e3 * (stamps[tracking[0]] - stamps[0]):.0f} ms of"
          f" wall time, {skipped} plant ticks skipped; {referenced[0]} samples held before it,"
          f" the reference {linked:.2f} s after the restart)")
    assert resumed < 0.2
    assert np.all(np.abs(state["error"][tracking[0] + 100:]) < 0.05 * HOLD)


def test_kill_plant_controller_goes_safe_and_recovers(system: System) -> None:
    client, diag = system.client, system.diagnostics
    # The machine at hand in this run: the longest gap between two of the controller's 1 kHz
    # commands as this process received them before the kill (the controller's stalls and this
    # process's; `piezo bench host` measures the host's alone). On a loaded machine the 0 V may
    # come later than the watchdog's timeout by such a stall of each.
    before = system.commands.take()[:, 0]
    host_stall = float(np.diff(before).max()) if before.size > 1 else 0.0
    killed = system.kill("plant")
    client.spin_for(1.0)
    commands = system.commands.take()
    controller = diag.fresh(client, "/controller")
    later = commands[commands[:, 0] > killed]  # the last commands in flight, then the hold
    held = np.flatnonzero(later[:, 1] == 0.0)
    assert held.size and np.all(later[held[0]:, 1] == 0.0)  # then 0 V, repeated while it waits
    print(f"\nplant killed: the controller published 0 V {1e3 * (later[held[0], 0] - killed):.0f}"
          f" ms later (displacement_timeout {TIMEOUT} s), {later.shape[0] - held[0]} times in"
          f" {1e3 * (later[-1, 0] - later[held[0], 0]):.0f} ms; longest command gap"
          f" before {1e3 * host_stall:.0f} ms")
    assert later[held[0], 0] - killed < TIMEOUT + 0.3 + 2 * host_stall
    assert later.shape[0] - held[0] > 10  # repeated, so that a restarted plant hears it
    assert controller["holding"] == "True" and diag.level("/controller") == 1
    assert "displacement stopped" in diag.latest["/controller"].message

    system.state.take()
    system.restart("plant")
    assert client.spin_until(lambda: len(system.state.rows) > 500, STARTUP_TIMEOUT)
    client.spin_for(0.5)
    stamps, state = system.state.take()
    assert state["command"][0] == pytest.approx(0.0, abs=1e-9)  # resumed from the held 0 V
    # No jump: the law's own steps, per sample period (rows this busy process missed, or
    # plant ticks skipped, span several periods). Without the bumpless resume the first step
    # is 4 V (test_core_safety); stale samples on a busy machine were seen to make 1.3 V.
    periods = np.maximum(1.0, np.round(np.diff(stamps) / 1e-3))
    assert np.max(np.abs(np.diff(state["command"])) / periods) < 2.5
    tracking = np.flatnonzero(np.abs(state["error"]) < 0.05 * HOLD)
    recovered = plant_time(stamps[:tracking[0] + 1])  # as above
    print(f"plant restarted: within 5 % of 50 um {1e3 * recovered:.0f} ms of plant time after"
          f" the first sample ({1e3 * (stamps[tracking[0]] - stamps[0]):.0f} ms of wall time);"
          f" peak {1e6 * np.max(state['displacement']):.2f} um")
    assert recovered < 0.2
    # No wind-up: 51 um measured on a quiet run; commands late by several periods on a loaded
    # machine add overshoot of their own (65 um seen with 60 % stale steps), hence the margin.
    assert np.max(state["displacement"]) < 1.4 * HOLD
    assert diag.fresh(client, "/controller")["holding"] == "False"
