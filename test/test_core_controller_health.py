"""What the controller says of its loop, without ROS: each accepted set logged once, the law,
layers and RMS tracking error of the report period in its report, a command saturated at a
voltage limit (a reference beyond the stage's range) WARN, a second publisher of its topics
ERROR; each logged once when it starts and once when it ends, never per sample."""

from __future__ import annotations

import logging
import math

from piezo_control.control.loop_health import SATURATION_TIME
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.interface import DISPLACEMENT, REFERENCE, VOLTAGE_COMMAND
from piezo_control.references.config import ReferenceConfig
from piezo_control.references.runtime import ReferenceRuntime
from piezo_control.safety.diagnostics import ERROR, OK, WARN

DT = 1e-3
MS = 1_000_000  # [ns]
PI = {"kp": 1000.0, "ki": 1e5, "period": DT, "start_ramp": 0.0}


class Harness:
    def __init__(self, values: dict | None = None) -> None:
        self.now = 0.0
        self.logged: list[tuple[int, str]] = []
        self.rt = ControllerRuntime.of({**PI, **(values or {})}, sim_time=False,
                                       clock=lambda: self.now, listening=lambda: True,
                                       log=lambda level, text: self.logged.append((level, text)))

    def run(self, samples: range, reference, stage) -> None:
        """``reference(k)`` (position, velocity) and ``stage(k)`` position at each sample."""
        for k in samples:
            self.now = k * DT
            position, velocity = reference(k)
            self.rt.on_reference(k * MS, ["stage"], ((position,), (velocity,), (0.0,)))
            self.rt.on_displacement(k * MS, ["stage"], [stage(k)])


def test_an_accepted_set_is_logged_once_with_what_changed():
    h = Harness({"kp": 11.0})
    h.rt.configure({"kp": 12.0, "ki": 1e5})  # ki unchanged: not said
    assert h.logged == [(logging.INFO, "set kp: 11.0 -> 12.0")]
    h.rt.configure({"mode": "adaptive", "feedforward": "hysteresis"})
    assert h.logged[1] == (logging.INFO, "set mode: pi -> adaptive, feedforward: none ->"
                                         " hysteresis")
    h.rt.configure({"kp": 12.0})  # nothing changed: nothing said
    assert len(h.logged) == 2 + sum(text.startswith("the controller") for _, text in h.logged)
    h.run(range(50), lambda k: (0.0, 0.0), lambda k: 0.0)  # samples log no set
    assert not any(text.startswith("set") for _, text in h.logged[2:])


def test_the_reference_generator_logs_each_set_once():
    logged: list[tuple[int, str]] = []
    refs = ReferenceRuntime(ReferenceConfig.of(), log=lambda level, text: logged.append(
        (level, text)))
    refs.configure({"frequency_end": 50.0})  # a band parameter, a sine: the wave is the same
    assert logged[-1] == (logging.INFO, "set frequency_end: 100.0 -> 50.0")
    refs.configure({"amplitude": 2e-5})
    assert logged[-1][1].startswith("reference: sine, amplitude 2e-05 m")
    assert logged[-1][1].endswith("(set amplitude: 1e-05 -> 2e-05)")
    assert len(logged) == 3


def test_the_report_says_law_layers_and_the_periods_rms_error():
    h = Harness({"learning": "repetitive", "notch_frequency": 300.0})
    h.run(range(1000), lambda k: (1e-6, 0.0), lambda k: 0.0)  # the stage held 1 um off
    report = h.rt.report()
    assert report.values["law"] == "pi" and report.values["feedforward"] == "none"
    assert report.values["learning"] == "repetitive" and report.values["notch"] == "300 Hz"
    assert report.values["rms_error"] == "1.000e-06"
    h.run(range(1000, 1500), lambda k: (0.0, 0.0), lambda k: 0.0)  # a new period: on target
    assert h.rt.report().values["rms_error"] == "0.000e+00"
    assert h.rt.report().values["rms_error"] == "none"  # no sample since


def test_a_command_saturated_at_a_voltage_limit_is_warned_once():
    """A 0.1 m sine on a stage that does not follow: the command sits at a limit; WARN in the
    report and one log, and one when it is off the limits again."""
    h = Harness()
    h.run(range(200), lambda k: (0.0, 0.0), lambda k: 0.0)
    assert h.rt.report().level == OK
    far = range(200, 1200)
    h.run(far, lambda k: (0.1 * math.sin(2 * math.pi * k * DT), 2 * math.pi * 0.1
                          * math.cos(2 * math.pi * k * DT)), lambda k: 0.0)
    report = h.rt.report()
    assert report.level == WARN and report.message.startswith(
        "saturated: the command sat at a voltage limit (-7.5 V or 7.5 V) for")
    assert report.message.endswith("the reference may be beyond the stage's range")
    assert float(report.values["at_voltage_limit"]) >= SATURATION_TIME
    warned = [text for level, text in h.logged if level == logging.WARNING]
    assert len(warned) == 1 and warned[0] == report.message
    h.run(range(1200, 2200), lambda k: (0.1, 0.0), lambda k: 0.0)  # still: no second log
    assert h.rt.report().level == WARN
    assert len([1 for level, _ in h.logged if level == logging.WARNING]) == 1
    h.rt.reset()
    h.run(range(2200, 3200), lambda k: (0.0, 0.0), lambda k: 0.0)
    assert h.rt.report().level == OK
    assert h.logged[-1] == (logging.INFO, "the command is off its voltage limits again")


def test_a_second_publisher_is_an_error_while_it_lasts_and_logged_once():
    h = Harness()
    h.run(range(100), lambda k: (0.0, 0.0), lambda k: 0.0)
    one = {DISPLACEMENT: 1, REFERENCE: 1, VOLTAGE_COMMAND: 1}
    h.rt.health.on_publishers(one)
    assert h.rt.report().level == OK
    for _ in range(3):  # a look each report period: one log
        h.rt.health.on_publishers({**one, VOLTAGE_COMMAND: 2})
        report = h.rt.report()
        assert report.level == ERROR
        assert report.message == ("2 publishers of voltage_command: a second controller drives"
                                  " the same stage")
        assert report.values["publishers_voltage_command"] == "2"
    assert [t for lv, t in h.logged if lv == logging.WARNING] == [
        "2 publishers of voltage_command: a second controller drives the same stage"
        " (ros2 topic info -v voltage_command)"]
    h.rt.health.on_publishers(one)
    assert h.rt.report().level == OK
    assert h.logged[-1] == (logging.INFO, "voltage_command has one publisher again")
    h.rt.health.on_publishers({**one, DISPLACEMENT: 2})
    assert "a second plant" in h.rt.report().message


def test_a_reference_beyond_a_nanopositioners_stroke_is_refused():
    from piezo_control.references.config import REACH

    refs = ReferenceRuntime(ReferenceConfig.of())
    for changes, reason in (({"amplitude": 1.0}, "amplitude must be <= 0.001 m, got 1"),
                            ({"offset": 6e-4, "amplitude": -5e-4},
                             "|offset| + |amplitude| (0.0011 m) must be at most 0.001 m")):
        try:
            refs.configure(changes)
        except ValueError as error:
            assert str(error).startswith(reason)
        else:
            raise AssertionError(f"{changes} accepted")
    assert refs.config.amplitude == 10e-6
    refs.configure({"offset": REACH / 2, "amplitude": REACH / 2})  # at the bound: taken
    assert refs.config.offset + refs.config.amplitude == REACH
