"""Core tests of piezo_control.safety and the controller runtime's use of it: watchdogs,
sample checks and drop counts, the safe output and the bumpless resume after an outage, on the
offline PX300 stage (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_helpers import demo_params

from piezo_control.control.runtime import ControllerRuntime
from piezo_control.plant.presets import PX300
from piezo_control.plant.stage import Stage
from piezo_control.safety.command_input import LOST_AFTER, CommandInput
from piezo_control.safety.diagnostics import OK, WARN
from piezo_control.safety.displacement import (
    DUPLICATE,
    EMPTY,
    MALFORMED,
    NON_FINITE,
    OUT_OF_ORDER,
    WRONG_JOINT,
    DisplacementChecks,
    joint_value,
)
from piezo_control.safety.watchdog import Watchdog

DT = 1e-3
MS = 1_000_000  # [ns]
GAINS = demo_params()["controller"]


class Clock:
    """The runtime's clock, set by the test [s]."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def realtime(values: dict | None = None, **options) -> tuple[ControllerRuntime, Clock]:
    """A real-time controller runtime whose commands are heard, on a clock of the test's."""
    clock = Clock()
    options = {"sim_time": False, "listening": lambda: True, **options}
    return ControllerRuntime.of({"period": DT, **(values or {})}, clock=clock, **options), clock


def reference(stamp_ns: int, position: float) -> tuple:
    """A reference message's (stamp, names, (positions, velocities, accelerations))."""
    return stamp_ns, ["stage"], ((position,), (0.0,), (0.0,))


def test_watchdog_arms_on_the_first_input_and_trips_once_per_outage():
    dog = Watchdog(0.1)
    assert dog.waiting and not dog.check(100.0)  # nothing received yet: nothing to lose
    assert not dog.feed(0.0)
    assert not dog.check(0.1)  # silent for exactly the timeout: still alive
    assert dog.check(0.1001) and dog.expired
    assert not dog.check(5.0)  # one trip per outage
    assert dog.feed(5.0) and not dog.expired  # this input ends the outage
    assert dog.check(5.2) and dog.trips == 2


@pytest.mark.parametrize(("names", "values", "expected"), [
    (["stage"], [1e-6], 1e-6),
    (["other", "stage"], [0.0, 2e-6], 2e-6),
    (["other"], [1e-6], WRONG_JOINT),
    ([], [], WRONG_JOINT),
    (["stage"], [], EMPTY),
    (["stage"], [math.nan], NON_FINITE),
    (["stage"], [-math.inf], NON_FINITE),
])
def test_joint_value(names, values, expected):
    assert joint_value(names, values, "stage") == expected


def test_displacement_checks_give_x1_and_dt_or_the_reason():
    checks = DisplacementChecks("stage", DT)
    assert checks.accept(["stage"], [1e-6], 10 * MS, False) == (1e-6, DT)  # first: nominal dt
    assert checks.accept(["stage"], [math.nan], 11 * MS, False) == NON_FINITE
    assert checks.accept(["stage"], [], 11 * MS, False) == EMPTY
    assert checks.accept(["x"], [1e-6], 11 * MS, False) == WRONG_JOINT
    assert checks.accept(["stage"], [1e-6], 10 * MS, False) == DUPLICATE
    assert checks.accept(["stage"], [1e-6], 9 * MS, False) == OUT_OF_ORDER
    assert checks.accept(["stage"], [2e-6], 12 * MS, False) == (2e-6, pytest.approx(2e-3))
    assert checks.accept(["stage"], [2e-6], 30 * MS, False) == (2e-6, DT)  # a gap: nominal dt
    assert checks.accept(["stage"], [3e-6], 1 * MS, True) == (3e-6, DT)  # restart: any stamp


def test_displacement_input_drops_and_counts_each_fault():
    rt, _ = realtime()
    rt.on_reference(*reference(0, 0.0))
    assert rt.on_displacement(10 * MS, ["stage"], [1e-6])[0] == 10 * MS
    assert rt.on_displacement(11 * MS, ["stage"], [math.nan]) is None
    assert rt.on_displacement(11 * MS, ["stage"], [math.inf]) is None
    assert rt.on_displacement(11 * MS, ["stage"], []) is None
    assert rt.on_displacement(11 * MS, ["x"], [1e-6]) is None
    assert rt.on_displacement(10 * MS, ["stage"], [1e-6]) is None  # the same stamp again
    assert rt.on_displacement(9 * MS, ["stage"], [1e-6]) is None  # older
    assert rt.on_displacement(12 * MS, ["stage"], [2e-6]) is not None
    rt.malformed_displacement()
    for _ in range(2):
        rt.malformed_reference()
    rt.on_reference(13 * MS, ["x"], ((0.0,), (), ()))  # no position for the joint
    assert dict(rt.dropped) == {NON_FINITE: 2, EMPTY: 1, WRONG_JOINT: 1, DUPLICATE: 1,
                                OUT_OF_ORDER: 1, MALFORMED: 1}
    assert rt.samples == 2
    report = rt.report()
    assert report.level == OK
    assert report.values["dropped_non_finite"] == "2"
    assert report.values["dropped_reference"] == "3"
    assert "10 messages dropped" in report.message


def test_after_an_outage_any_stamp_restarts_the_stream():
    """A restarted plant may restart its (simulated) clock: its samples must be taken."""
    rt, clock = realtime({"displacement_timeout": 0.1})
    rt.on_displacement(5000 * MS, ["stage"], [0.0])
    clock.now = 0.2
    assert rt.check_watchdog() == 0.0
    assert rt.on_displacement(1 * MS, ["stage"], [0.0]) is not None
    assert rt.on_displacement(1 * MS, ["stage"], [0.0]) is None  # then the checks apply again
    assert rt.dropped[DUPLICATE] == 1


def test_reports_waiting_holding_and_running():
    rt, clock = realtime({"voltage_min": 1.0, "voltage_max": 5.0, "displacement_timeout": 0.05})
    assert rt.report().level == WARN and "waiting" in rt.report().message
    rt.on_displacement(MS, ["stage"], [0.0])
    assert rt.report().level == OK
    clock.now = 0.06
    assert rt.check_watchdog() == 1.0
    report = rt.report()
    # 0 V is outside [1, 5] V here: the safe output is the nearest limit
    assert report.level == WARN and "holding 1 V" in report.message
    assert report.values["displacement_timeouts"] == "1" and report.values["holding"] == "True"


def closed_loop_outage(mode: str) -> tuple[np.ndarray, np.ndarray]:
    """The px300 stage held at 50 um, displacement lost for 0.5 s from t = 1 s (the plant
    drops to 0 V 0.1 s into it, the stage falls back to 0 um), then back: command, x."""
    rt, clock = realtime(dict(GAINS, mode=mode, displacement_timeout=0.1,
                              feedforward="lugre" if mode == "adaptive" else "hysteresis"))
    stage = Stage(PX300)
    commands, positions, u = [], [], 0.0
    for k in range(2500):
        clock.now = k * DT
        if 1000 <= k < 1500:
            held = rt.check_watchdog()  # the node publishes it; the plant applies it
            u = u if held is None else held
        else:
            rt.on_reference(*reference(k * MS, 50e-6))
            _, u, _ = rt.on_displacement(k * MS, ["stage"], [stage.measure()])
        commands.append(u)
        positions.append(stage.measure())
        stage.step(u, DT)
    return np.array(commands), np.array(positions)


@pytest.mark.parametrize("mode", ["pi", "adaptive"])
def test_resume_after_an_outage_without_jump_or_windup(mode):
    """'No jump': the first command after the outage is the held 0 V, the command then moves
    by the law's own per-sample steps, its reference joining 50 um from the stage over
    start_ramp, and the stage returns to 50 um overshooting it by less than 4 um."""
    commands, x = closed_loop_outage(mode)
    # holding 50 um (the adaptive law 0.14 um off still: theta3_hat adapts since its start) on
    # about 3.125 V, the spring's 4 N: the bristles carry the rest, which depends on the path
    # there (measured 3.12 V with PI, 3.74 V with the adaptive law)
    assert x[1099] == pytest.approx(50e-6, abs=0.2e-6)
    assert 2.5 < commands[1099] < 4.0
    assert commands[1100] == 0.0  # the watchdog's hold
    assert commands[1500] == pytest.approx(0.0, abs=1e-9)  # resumed exactly from it
    steps = np.abs(np.diff(commands[1500:]))
    print(f"\n{mode}: largest command step after the resume {steps.max():.3f} V, peak"
          f" {1e6 * x[1500:].max():.2f} um")
    # the law's reference joins 50 um over start_ramp: measured 0.081 V (PI), 0.072 V
    # (adaptive); without the ramp 0.208 V (PI: ki e dt at 50 um) and 0.17 V
    assert steps.max() < 0.12
    assert x[1500:].max() < 54e-6  # measured 53.4 um (PI, behind the ramp), 50.1 um (adaptive)
    settled = np.flatnonzero(np.abs(x[1500:] - 50e-6) < 1e-6)[0] * DT
    assert settled < 0.15  # measured 79 ms (PI), 93 ms (adaptive)


def test_command_input_holds_counts_and_drops_to_zero():
    cmd = CommandInput(timeout=0.1, joint="stage", period=1e-3)
    assert cmd.take(0.0) == 0.0 and cmd.stale == 1  # nothing received: 0 V
    assert cmd.report().level == WARN
    cmd.receive(math.nan, 0.0)
    cmd.receive(math.inf, 0.0)
    assert cmd.dropped == 2 and cmd.take(0.001) == 0.0
    cmd.receive(4.0, 0.002)
    assert cmd.take(0.002) == 4.0 and cmd.report().level == OK
    assert cmd.take(0.05) == 4.0 and cmd.stale == 3  # held (zero-order hold), counted stale
    assert cmd.take(0.103) == 0.0 and cmd.watchdog.trips == 1  # dead controller: 0 V
    report = cmd.report()
    assert report.level == WARN and report.values["command_timeouts"] == "1"
    cmd.receive(-1.0, 0.2)
    assert cmd.take(0.2) == -1.0 and not cmd.watchdog.expired
    assert cmd.report().values["stale_share"] == f"{4 / 6:.6f}"
    cmd.reset()
    assert (cmd.steps, cmd.stale, cmd.dropped, cmd.take(0.3)) == (0, 0, 0, 0.0)


def test_a_late_answer_to_an_older_sample_is_not_taken_for_the_newest():
    """The plant must not step on the answer to sample k-1 as if it were sample k's: it would
    stop waiting and stay a sample behind while the answers stay late."""
    cmd = CommandInput(timeout=1.0, joint="stage", period=1e-3)
    cmd.sampled(0)  # sample 0
    cmd.receive(1.0, 0.0)
    assert cmd.answered and cmd.take(0.001) == 1.0 and cmd.stale == 0
    cmd.sampled(1_000_000)  # sample 1, its answer late
    assert not cmd.answered and cmd.take(0.002) == 1.0 and cmd.stale == 1
    cmd.sampled(2_000_000)  # sample 2
    cmd.receive(2.0, 0.0025)  # sample 1's answer, after the step
    assert not cmd.answered  # sample 2's is still owed: wait for it
    cmd.receive(3.0, 0.0026)
    assert cmd.answered and cmd.take(0.003) == 3.0 and cmd.stale == 1


def test_a_lost_answer_costs_lost_after_steps_not_every_step_after():
    cmd = CommandInput(timeout=1.0, joint="stage", period=1e-3)
    cmd.sampled(0)  # sample 0's answer is lost
    stale_steps = []
    for k in range(1, LOST_AFTER + 10):
        stale_before = cmd.stale
        cmd.take(k * 1e-3)
        stale_steps.append(cmd.stale - stale_before)
        cmd.sampled(k * 1_000_000)  # sample k, answered
        cmd.receive(float(k), k * 1e-3 + 3e-4)
    assert stale_steps == [1] * (LOST_AFTER + 1) + [0] * 8
    assert cmd.answered
