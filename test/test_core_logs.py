"""Core tests of what the nodes log and how /diagnostics rates a loop (no ROS): the runtimes
decide, the nodes only log. Drops said once per change, the plant's watchdog and the reference
generator's waveform said, WARN for a loop that does not hold its rate."""

from __future__ import annotations

import logging

from piezo_control.control.runtime import ControllerRuntime
from piezo_control.plant.random_stages import draw_stage
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.references.config import ReferenceConfig
from piezo_control.references.runtime import ReferenceRuntime
from piezo_control.safety.command_input import CommandInput
from piezo_control.safety.diagnostics import OK, WARN
from piezo_control.safety.displacement import HEALTHY_SAMPLES

DT = 1e-3
STAMP = 1_000_000  # [ns] a period
MS = 1_000_000  # [ns]


class Log(list):
    def __call__(self, level: int, message: str) -> None:
        self.append((level, message))

    def warnings(self) -> list[str]:
        return [message for level, message in self if level == logging.WARNING]


class Loop:
    """A real-time controller runtime fed by the test at 1 kHz, its watchdog checked every
    10 ms as the node's timer does."""

    def __init__(self, **values: object) -> None:
        self.log = Log()
        self.now = 0.0
        self.rt = ControllerRuntime.of({"period": DT, **values}, sim_time=False,
                                       clock=lambda: self.now, listening=lambda: True,
                                       log=self.log)
        self.k = 0

    def run(self, samples: int, stamp=lambda k: k * MS, names=("stage",)) -> None:
        for _ in range(samples):
            self.now = self.k * DT
            self.rt.on_displacement(stamp(self.k), list(names), [1e-6])
            if self.k % 10 == 0:
                self.rt.check_watchdog()
            self.k += 1


def test_unstamped_samples_are_said_once_not_every_watchdog_trip():
    loop = Loop()
    loop.run(2000, stamp=lambda k: 0)  # unstamped: every sample after the first a duplicate
    warnings = loop.log.warnings()
    # the restart after each trip lets one sample through: about 18 trips in 2 s, said twice
    assert loop.rt.watchdog.trips > 10
    assert len(warnings) == 2, warnings
    assert warnings[0].startswith("displacement dropped: duplicate_stamp (unstamped samples?),")
    assert "every sample since the last one used was dropped" in warnings[1]
    loop.run(HEALTHY_SAMPLES, stamp=lambda k: k * MS)  # stamped again
    assert loop.log[-1][0] == logging.INFO and "used again" in loop.log[-1][1]
    assert "duplicate_stamp" in loop.log[-1][1]
    last = (loop.k - 1) * MS
    loop.run(20, stamp=lambda k: last)  # the same fault once more is news again
    assert len(loop.log.warnings()) == 3 and "duplicate_stamp" in loop.log.warnings()[-1]


def test_a_silent_stream_is_said_at_each_outage():
    loop = Loop()
    loop.run(50)
    loop.now += 0.5
    loop.rt.check_watchdog()
    loop.run(50)
    loop.now += 0.5
    loop.rt.check_watchdog()
    warnings = loop.log.warnings()
    assert len(warnings) == 2 and all("displacement stopped" in w for w in warnings)


def test_each_new_drop_reason_is_said_with_its_count():
    loop = Loop()
    loop.run(30)
    for _ in range(3):
        loop.rt.malformed_displacement()
    loop.run(1)
    assert loop.log.warnings() == [
        "displacement dropped: malformed (bytes that are no JointState), 3 so far"]


def test_a_plant_of_a_drawn_stage_says_which_stage_it_drew():
    said = PlantRuntime.of({"stage_seed": 1003}).sampling()
    assert said.startswith(f"sampling random1003 ({draw_stage(1003).description}) at 1000 Hz")


def test_the_plant_says_when_its_watchdog_trips_and_when_commands_return():
    log = Log()
    plant = PlantRuntime.of({"command_timeout": 0.01}, log)
    assert "sampling px300 at 1000 Hz" in plant.sampling()
    for k in range(5):
        plant.on_command(1.0, k * DT)
        plant.tick(k, k * DT, k * STAMP)
    assert log == []
    for k in range(5, 100):  # no commands
        plant.tick(k, k * DT, k * STAMP)
    assert log == [(logging.WARNING, "no voltage_command for over 0.01 s: the stage gets 0 V")]
    plant.on_command(1.0, 0.1)
    plant.on_command(1.0, 0.101)
    assert log[1:] == [(logging.INFO, "voltage_command back: the stage follows it again")]


def test_the_reference_generator_says_its_waveform_at_start_and_each_change():
    log = Log()
    refs = ReferenceRuntime(ReferenceConfig.of(), log=log)
    assert log == [(logging.INFO, "reference: sine, amplitude 1e-05 m, offset 0 m, 1 Hz,"
                                  " published at 1000 Hz")]
    refs.configure({"frequency": 1.0})  # the same wave: nothing to say
    assert len(log) == 1
    refs.configure({"waveform": "square", "amplitude": 2e-5})
    assert log[-1][1].startswith("reference: square, amplitude 2e-05 m")
    assert len(log) == 2


def test_a_plant_whose_commands_come_late_is_warn():
    """52 % stale steps over a report period (as on a loaded machine): WARN, though no
    watchdog tripped; the next period with every command fresh is OK again."""
    cmd = CommandInput(timeout=0.1, joint="stage", period=DT)
    for k in range(1000):
        if k % 25 < 12:
            cmd.receive(1.0, k * DT)
        cmd.take(k * DT)
    report = cmd.report()
    assert report.level == WARN and report.message.startswith("not holding the rate: 52%")
    assert report.values["recent_stale_share"] == "0.520000"
    for k in range(1000, 2000):
        cmd.receive(1.0, k * DT)
        cmd.take(k * DT)
    assert cmd.report().level == OK


def test_a_watchdog_trip_since_the_last_report_is_warn():
    cmd = CommandInput(timeout=0.01, joint="stage", period=DT)
    for k in range(200):
        if not 50 <= k < 100:  # the controller paused for 50 ms
            cmd.receive(1.0, k * DT)
        cmd.take(k * DT)
    report = cmd.report()
    assert report.level == WARN and "1 command timeouts since the last report" in report.message
    for k in range(200, 400):
        cmd.receive(1.0, k * DT)
        cmd.take(k * DT)
    assert cmd.report().level == OK
    loop = Loop()
    loop.run(50)
    loop.now += 0.5
    loop.rt.check_watchdog()
    loop.run(50)
    assert "1 displacement timeouts since the last report" in loop.rt.report().message
    assert loop.rt.report().level == OK


def test_a_controller_of_another_joint_says_so_once_with_both_names_and_holds():
    loop = Loop()
    loop.rt = ControllerRuntime.of({"period": DT, "joint": "x"}, sim_time=False,
                                   clock=lambda: loop.now, listening=lambda: True, log=loop.log)
    held = []
    for k in range(300):
        loop.now = k * DT
        assert loop.rt.on_displacement(k * MS, ["stage"], [1e-6]) is None
        assert loop.rt.on_reference(k * MS, ["stage"], ((1e-6,), (0.0,), (0.0,))) is None
        held.append(loop.rt.check_watchdog())
    assert set(held) == {0.0}  # the safe output, throughout
    assert loop.log.warnings() == [
        "reference dropped: it names stage, the controller's joint is x",
        "displacement dropped: wrong_joint (it names stage, the controller's joint is x),"
        " 1 so far"]


def test_joint_is_a_read_only_parameter_of_each_loop_node():
    from piezo_control.control.config import CONTROLLER_PARAMS
    from piezo_control.plant.config import PLANT_PARAMS
    from piezo_control.references.config import REFERENCE_PARAMS

    for table in (PLANT_PARAMS, REFERENCE_PARAMS, CONTROLLER_PARAMS):
        assert table["joint"].default == "stage" and table["joint"].read_only
