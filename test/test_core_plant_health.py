"""A second controller on one stage, as the plant says it without ROS: a second publisher of
voltage_command is logged once (WARN), an ERROR of the plant's status while it lasts, and logged
once when it is gone; the node looks at the graph each report period, never per sample."""

from __future__ import annotations

import logging

from piezo_control.params.interface import VOLTAGE_COMMAND
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.safety.diagnostics import ERROR

SECOND = "2 publishers of voltage_command: a second controller drives the same stage"


def test_a_second_voltage_command_publisher_is_an_error_while_it_lasts_and_logged_once():
    logged: list[tuple[int, str]] = []
    rt = PlantRuntime.of({}, log=lambda level, text: logged.append((level, text)))
    assert "publishers_voltage_command" not in rt.report().values  # no look yet: offline
    rt.on_command(1.0, 0.0)
    rt.publishers.on_publishers({VOLTAGE_COMMAND: 1})
    alone = rt.report()
    assert alone.level != ERROR
    assert alone.values["publishers_voltage_command"] == "1"
    for _ in range(3):  # a look each report period: one log
        rt.publishers.on_publishers({VOLTAGE_COMMAND: 2})
        report = rt.report()
        assert report.level == ERROR
        assert report.message == SECOND
        assert report.values["publishers_voltage_command"] == "2"
        assert {k: v for k, v in report.values.items() if k != "publishers_voltage_command"} == {
            k: v for k, v in alone.values.items() if k != "publishers_voltage_command"}
    assert [text for level, text in logged if level == logging.WARNING] == [
        f"{SECOND} (ros2 topic info -v voltage_command)"]
    rt.publishers.on_publishers({VOLTAGE_COMMAND: 1})
    assert rt.report().level != ERROR
    assert logged[-1] == (logging.INFO, "voltage_command has one publisher again")


def test_the_count_survives_a_restart():
    rt = PlantRuntime.of({})
    rt.publishers.on_publishers({VOLTAGE_COMMAND: 2})
    rt.restart()  # ~/reset: the graph is what it was
    assert rt.report().level == ERROR
