"""Core tests of the controller runtime (piezo_control.control.runtime): every decision
the controller node makes, without ROS. The sample checks, drop counts, reports and the outage
on the stage are in test_core_safety.py."""

from __future__ import annotations

import logging
import math

import pytest

from piezo_control.control.controller import Controller
from piezo_control.control.reference_buffer import (
    MAX_EXTRAPOLATION,
    ReferenceBuffer,
    joint_reference,
)
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.references.waveforms import ReferencePoint, Waveform

DT = 1e-3
MS = 1_000_000  # [ns]
PI = {"kp": 1000.0, "ki": 1e5, "period": DT, "start_ramp": 0.0}  # the reference at once
FIELD = {name: i for i, name in enumerate(STATE_FIELDS)}


class Clock:
    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


class Harness:
    """A runtime on a clock of the test's, with a switch for voltage_command's subscriber and
    the log it writes."""

    def __init__(self, values: dict | None = None, sim_time: bool = False,
                 listening: bool = True) -> None:
        self.clock = Clock()
        self.listening = listening
        self.asked = 0
        self.logged: list[tuple[int, str]] = []
        self.rt = ControllerRuntime.of({**PI, **(values or {})}, sim_time=sim_time,
                                       clock=self.clock, listening=self._listening,
                                       log=lambda level, text: self.logged.append((level, text)))

    def _listening(self) -> bool:
        self.asked += 1
        return self.listening

    def reference(self, k: int, position: float, velocity: float = 0.0,
                  acceleration: float = 0.0, stamp_ns: int | None = None):
        stamp = k * MS if stamp_ns is None else stamp_ns
        return self.rt.on_reference(stamp, ["stage"], ((position,), (velocity,), (acceleration,)))

    def sample(self, k: int, x1: float, stamp_ns: int | None = None):
        self.clock.now = k * DT
        return self.rt.on_displacement(k * MS if stamp_ns is None else stamp_ns, ["stage"], [x1])


def value(output, name: str) -> float:
    return output[2][FIELD[name]]


# --------------------------------------------------------------------------------------------
# One path: the runtime's output is the law's
# --------------------------------------------------------------------------------------------

def test_the_output_is_the_laws_step_on_the_checked_sample():
    h, law = Harness(), Controller(PI)
    for k in range(20):
        h.reference(k, 1e-6 * k)
        x1 = 0.9e-6 * k
        stamp, command, state = h.sample(k, x1)
        assert stamp == k * MS
        assert command == law.step(ReferencePoint(1e-6 * k, 0.0, 0.0), x1, DT)
        assert state == law.state_values() and state[FIELD["command"]] == command
    assert h.rt.samples == 20


# --------------------------------------------------------------------------------------------
# No subscriber of voltage_command yet
# --------------------------------------------------------------------------------------------

def test_unheard_samples_get_the_safe_output_and_the_law_waits():
    h = Harness({"voltage_min": 1.0, "voltage_max": 5.0}, listening=False)
    h.reference(0, 10e-6)
    outputs = [h.sample(k, 0.0) for k in range(5)]
    assert [o[1] for o in outputs] == [1.0] * 5  # the safe output, the nearest limit to 0 V
    assert all(value(o, "integrator") == 0.0 for o in outputs)  # nothing integrated
    assert h.rt.samples == 0 and not h.rt.heard
    assert h.logged == [(logging.INFO, "no subscriber of voltage_command yet: holding 1 V,"
                                       " the law waits")]  # once, not per sample
    h.listening = True
    first = h.sample(5, 0.0)
    assert first[1] == pytest.approx(1.0, abs=1e-12)  # resumes from what the stage got
    assert h.logged[-1] == (logging.INFO, "voltage_command has a subscriber: the law runs")
    asked = h.asked
    later = h.sample(6, 0.0)
    assert h.asked == asked  # asked only until heard
    assert later[1] > first[1]  # the law runs: the error integrates
    assert h.rt.samples == 2


def test_in_lockstep_the_commands_are_heard_from_the_start():
    h = Harness(sim_time=True, listening=False)
    h.reference(0, 1e-6)
    assert h.sample(0, 0.0)[1] == pytest.approx(1000.0 * 1e-6 + 1e5 * 1e-6 * DT)
    assert h.asked == 0 and h.rt.samples == 1


# --------------------------------------------------------------------------------------------
# Reference choice
# --------------------------------------------------------------------------------------------

def test_realtime_takes_the_latest_reference_advanced_to_the_sample():
    h = Harness()
    h.reference(0, 1e-6, 1e-3, 2.0)
    out = h.sample(1, 0.0)  # 1 ms later: xm + xm' t + xm'' t^2 / 2
    assert value(out, "reference") == pytest.approx(1e-6 + 1e-3 * 1e-3 + 0.5 * 2.0 * 1e-6,
                                                     rel=1e-12)
    assert value(out, "reference_velocity") == pytest.approx(1e-3 + 2.0 * 1e-3, rel=1e-12)
    assert value(out, "reference_acceleration") == 2.0
    h.reference(0, 1e-6, 1e-3, 2.0, stamp_ns=5 * MS)
    assert value(h.sample(5, 0.0), "reference") == 1e-6  # the same stamp: as it came


def test_realtime_extrapolates_a_stale_reference_by_at_most_max_extrapolation():
    h = Harness()
    h.reference(0, 1e-6, 1e-3, 0.0)
    out = h.sample(10, 0.0)  # 10 ms old
    assert value(out, "reference") == pytest.approx(1e-6 + 1e-3 * MAX_EXTRAPOLATION, rel=1e-12)
    h = Harness()
    h.reference(0, 1e-6, 1e-3, 0.0, stamp_ns=20 * MS)
    assert value(h.sample(11, 0.0), "reference") == 1e-6  # only from the future: not moved back


def square_references(phase_ns: int, count: int) -> list[tuple[int, ReferencePoint]]:
    """A 0-50 um 1 Hz square's references from a generator ``phase_ns`` after the samples."""
    wave = Waveform("square", 25e-6, 25e-6, 1.0)
    return [(k * MS + phase_ns, wave.evaluate((k * MS + phase_ns) * 1e-9))
            for k in range(count)]


def test_realtime_interpolates_the_references_around_the_samples_instant():
    """A generator in another process runs at its own phase; with its references sent ahead
    of their instants, each sample gets the waveform at its own instant, edges included."""
    wave = Waveform("square", 25e-6, 25e-6, 1.0)
    h = Harness()
    references = square_references(370_000, 1000)
    errors = []
    for k in range(995):
        for stamp, point in references[k:k + 5] if k == 0 else references[k + 4:k + 5]:
            h.reference(0, *point, stamp_ns=stamp)  # each 5 ms ahead
        reference = value(h.sample(k, 0.0), "reference")
        errors.append(abs(reference - wave.evaluate(k * DT).position))
    # Exact but where one of the two edges starts or ends between two references: there
    # within 5 nm (extrapolating the latest misses an edge by up to 0.5 um)
    assert sum(error > 1e-15 for error in errors) <= 4
    assert max(errors) < 5e-9


def test_reference_buffer_gives_the_point_between_the_references_around_a_stamp():
    buffer = ReferenceBuffer()
    assert buffer.at(0) is None
    buffer.add(MS, (1.0, 2.0, 0.0))
    assert buffer.at(MS - 1) is None  # all later
    assert buffer.at(MS) == (1.0, 2.0, 0.0)  # its own
    assert buffer.at(MS + 1) is None  # none later
    buffer.add(3 * MS, (1.004, 2.0, 0.0))
    assert buffer.at(2 * MS) == pytest.approx((1.002, 2.0, 0.0), rel=1e-12)  # the line
    buffer.add(0, (5.0, 0.0, 0.0))  # a stamp back: a new publisher, the buffer starts again
    assert buffer.at(0) == (5.0, 0.0, 0.0) and buffer.at(2 * MS) is None


def test_without_a_reference_the_stage_is_held_where_the_first_sample_found_it():
    h = Harness()
    first, second = h.sample(0, 5e-6), h.sample(1, 6e-6)
    assert value(first, "reference") == value(second, "reference") == 5e-6
    assert value(second, "reference_velocity") == 0.0
    assert second[1] < 0.0  # the stage is above its target: the command pulls it back
    h.reference(2, 1e-6)
    assert value(h.sample(2, 6e-6), "reference") == 1e-6


def ramp_run(h: Harness, samples: range, stage: float = 0.0) -> list[float]:
    """The law's reference at each sample of a stage held at ``stage``, the references 20 um
    from the start."""
    positions = []
    for k in samples:
        h.reference(k, 20e-6)
        positions.append(value(h.sample(k, stage), "reference"))
    return positions


def test_the_law_joins_the_reference_from_the_stage_over_start_ramp():
    """A start (here the first sample heard), and the first reference after a held position,
    ramp the law's reference over start_ramp from the stage's position: no 20 um step."""
    h = Harness({"start_ramp": 0.1}, listening=False)
    h.sample(0, 3e-6)
    h.listening = True
    joined = ramp_run(h, range(1, 151), 3e-6)
    assert joined[0] == pytest.approx(3e-6)  # from the stage's position
    steps = [b - a for a, b in zip(joined, joined[1:])]
    assert max(abs(step) for step in steps) < 20e-6 / 100 * 2  # at most twice a linear ramp's
    assert joined[99] < 20e-6 and joined[100:] == [20e-6] * 50  # joined after 0.1 s
    held = Harness({"start_ramp": 0.1})
    assert value(held.sample(0, 5e-6), "reference") == 5e-6  # no reference yet: held there
    replaced = ramp_run(held, range(1, 102), 5e-6)
    assert replaced[0] == pytest.approx(5e-6) and replaced[-1] == 20e-6
    assert ramp_run(Harness({"start_ramp": 0.0}), range(1))[0] == 20e-6  # 0: at once


def test_lockstep_takes_the_reference_of_the_samples_stamp():
    h = Harness(sim_time=True)
    for k in range(4):
        h.reference(k, 1e-6 * (k + 1), 1e-3)
    assert value(h.sample(1, 0.0), "reference") == 2e-6  # exactly t_k's, not the latest
    half = h.sample(2, 0.0, stamp_ns=2 * MS + MS // 2)  # between two: the earlier, advanced
    assert value(half, "reference") == pytest.approx(3e-6 + 1e-3 * 0.5e-3, rel=1e-12)


def test_a_lockstep_sample_waits_for_its_reference():
    h = Harness(sim_time=True)
    h.reference(0, 1e-6)
    assert h.sample(1, 0.0) is None  # reference t_1 not in yet: it waits
    assert h.rt.pending is not None and h.rt.samples == 0
    released = h.reference(1, 2e-6)  # its reference releases it
    assert released[0] == 1 * MS and value(released, "reference") == 2e-6
    assert h.rt.pending is None and h.rt.samples == 1
    assert h.reference(2, 3e-6) is None  # nothing waits


def test_reference_buffer_keeps_the_latest_at_or_before_each_stamp():
    buffer = ReferenceBuffer(depth=3)
    assert not buffer.ready(0)
    for k in range(4):
        buffer.add(k * MS, (float(k), 1.0, 0.0))
    assert buffer.ready(3 * MS) and not buffer.ready(3 * MS + 1)
    assert buffer.take(2 * MS) == ((2.0, 1.0, 0.0), 0.0)
    assert buffer.take(2 * MS + 500) == ((2.0, 1.0, 0.0), pytest.approx(5e-7))
    assert buffer.take(1 * MS) == ((2.0, 1.0, 0.0), 0.0)  # older ones are gone: not advanced back


@pytest.mark.parametrize(("names", "point", "expected"), [
    (["stage"], ((1.0,), (2.0,), (3.0,)), (1.0, 2.0, 3.0)),
    (["x", "stage"], ((0.0, 1.0), (), ()), (1.0, 0.0, 0.0)),  # positions only: 0
    (["x"], ((1.0,), (2.0,), (3.0,)), None),
    (["stage"], (), None),  # no point
    (["stage"], ((), (2.0,), (3.0,)), None),  # no position for the joint
    (["stage"], ((math.nan,), (0.0,), (0.0,)), None),
    (["stage"], ((1.0,), (math.inf,), (0.0,)), None),
])
def test_joint_reference(names, point, expected):
    assert joint_reference(names, point, "stage") == expected


def test_unusable_references_are_counted_and_change_nothing():
    h = Harness()
    h.reference(0, 1e-6)
    h.rt.on_reference(1 * MS, ["stage"], ((math.nan,), (0.0,), (0.0,)))
    h.rt.on_reference(1 * MS, ["other"], ((2e-6,), (0.0,), (0.0,)))
    h.rt.malformed_reference()
    assert h.rt.dropped_reference == 3
    assert value(h.sample(0, 0.0), "reference") == 1e-6


# --------------------------------------------------------------------------------------------
# Watchdog
# --------------------------------------------------------------------------------------------

def test_realtime_watchdog_repeats_the_safe_output_while_no_displacement_comes():
    h = Harness({"displacement_timeout": 0.05})
    assert h.rt.check_watchdog() == 0.0  # before the first sample too: a waiting plant hears it
    h.reference(0, 1e-6)
    h.sample(0, 0.0)
    h.clock.now = 0.05
    assert h.rt.check_watchdog() is None  # alive for exactly the timeout
    h.clock.now = 0.06
    assert h.rt.check_watchdog() == 0.0 and h.rt.check_watchdog() == 0.0
    warnings = [text for level, text in h.logged if level == logging.WARNING]
    assert warnings == ["displacement stopped for over 0.05 s: holding 0 V"]  # once an outage


def test_lockstep_watchdog_holds_once_as_a_stopped_clock_means_nothing_is_late():
    h = Harness({"displacement_timeout": 0.05}, sim_time=True)
    assert h.rt.check_watchdog() is None
    h.reference(0, 1e-6)
    h.sample(0, 0.0)
    h.clock.now = 0.06
    assert h.rt.check_watchdog() == 0.0
    assert h.rt.check_watchdog() is None


@pytest.mark.parametrize("mode", ["pi", "adaptive"])
def test_after_an_outage_the_law_resumes_from_the_safe_output_without_a_bump(mode):
    gains = ({"kp": 1e5, "ki": 1e7} if mode == "pi" else
             {"k1": 300.0, "k2": 100.0, "ke_initial": 0.1, "beta_3": 1e3})
    h = Harness({"mode": mode, "displacement_timeout": 0.05, **gains})
    for k in range(50):
        h.reference(k, 10e-6)
        before = h.sample(k, 5e-6)
    assert before[1] > 0.5 and value(before, "integrator" if mode == "pi" else "theta3_hat") != 0
    h.clock.now = 0.2
    assert h.rt.check_watchdog() == 0.0
    h.reference(300, 10e-6)
    resumed = h.sample(300, 8e-6)
    assert resumed[1] == pytest.approx(0.0, abs=1e-12)  # from the 0 V it held, not from before
    assert value(resumed, "velocity") == 0.0  # no difference taken across the gap
    h.reference(301, 10e-6)
    assert 0.0 < h.sample(301, 8e-6)[1] < 0.1  # then the law's own per-sample step


# --------------------------------------------------------------------------------------------
# Parameters, reset
# --------------------------------------------------------------------------------------------

def test_a_refused_set_changes_nothing_and_says_why():
    h = Harness()
    before = h.rt.config
    with pytest.raises(ValueError, match="kp must be >= 0"):
        h.rt.configure({"ki": 5.0, "kp": -1.0})
    with pytest.raises(ValueError, match="voltage_max is read-only"):
        h.rt.configure({"voltage_max": 5.0})
    assert h.rt.config is before
    h.rt.configure({"ki": 5.0})
    assert h.rt.config.laws.pi.ki == 5.0 and h.rt.config.laws.pi.kp == PI["kp"]


def test_reset_starts_a_new_run():
    h = Harness(sim_time=True)
    for k in range(5):
        h.reference(k, 1e-6)
        h.sample(k, 0.0)
    h.rt.on_displacement(5 * MS, ["x"], [0.0])
    h.sample(6, 0.0)  # waits for its reference
    h.rt.reset()
    assert h.rt.samples == 0 and sum(h.rt.dropped.values()) == 0 and h.rt.pending is None
    assert h.rt.law.state()["integrator"] == 0.0 and h.rt.report().message.startswith("waiting")
    assert h.sample(0, 0.0) is None  # the references went too: sample 0 waits for its own
    h.reference(0, 2e-6)
    assert h.rt.samples == 1  # a clock back at 0 is a new run, not out of order
