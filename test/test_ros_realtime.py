"""The request that keeps idle CPUs polling (realtime.hold_cpus_awake), for real: a real-time
plant holds /dev/cpu_dma_latency at 0 us while it runs, one with PIEZO_IDLE_POLL=0 or in
lockstep does not; where the request is refused the node says so and runs. Plant and controller
on one CPU (realtime.share_loop_cpu): with PIEZO_LOOP_CPU=auto every thread of a real-time plant
runs on the last CPU, in lockstep or without it on any."""

from __future__ import annotations

import os
import struct
import time
from pathlib import Path

import pytest
from ros_helpers import ROOT

from piezo_control.ros import realtime

POLL = 0.05  # [s]
START_TIMEOUT = 30.0  # [s] a node's start (imports) on a loaded machine
PARAMS = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
REQUEST = Path(realtime.CPU_LATENCY_REQUEST)
writable = pytest.mark.skipif(not os.access(REQUEST, os.W_OK),
                              reason=f"{REQUEST} not writable here")


def wait_for(condition: object, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(POLL)
    return condition()


def holds_request(pid: int) -> bool:
    return any(os.readlink(fd) == str(REQUEST) for fd in Path(f"/proc/{pid}/fd").iterdir()
               if fd.is_symlink())


# The plants the tests look at, by case: (environment over the suite's, extra arguments). The
# lockstep plant has PIEZO_LOOP_CPU=auto, which it ignores as it ignores the idle-CPU request.
PLANTS = {"real time": ({}, ()), "opted out": ({"PIEZO_IDLE_POLL": "0"}, ()),
          "loop cpu auto": ({"PIEZO_LOOP_CPU": "auto"}, ()),
          "lockstep": ({"PIEZO_LOOP_CPU": "auto"}, ("-p", "clock_mode:=lockstep"))}


@pytest.fixture(scope="module")
def started_plant(ros_env: dict[str, str], tmp_path_factory: pytest.TempPathFactory):
    """``started_plant(case)``: the plant of PLANTS[case] and its log once it logs that it waits
    (for a controller, or in lockstep for its peers); each case's plant is started once for the
    module (the real-time and lockstep ones serve two tests) and all are stopped after it."""
    from piezo_control.ros.processes import start_node, stop

    plants: dict[str, tuple[object, str]] = {}

    def started(case: str) -> tuple[object, str]:
        if case not in plants:
            env, extra = PLANTS[case]
            log = tmp_path_factory.mktemp("plant") / "plant.log"
            plant = start_node("plant", [*PARAMS, *extra], {**ros_env, **env}, log)
            plants[case] = plant, ""
            assert wait_for(lambda: "waiting for" in log.read_text(), START_TIMEOUT), (
                log.read_text())
            plants[case] = plant, log.read_text()
        return plants[case]

    yield started
    for plant, _ in plants.values():
        stop(plant)


@writable
def test_a_real_time_plant_keeps_idle_cpus_polling_while_it_runs(started_plant) -> None:
    plant, log = started_plant("real time")
    assert holds_request(plant.pid)
    assert struct.unpack("i", REQUEST.read_bytes()[:4]) == (0,)  # the kernel's target [us]
    assert "idle CPUs poll instead of halting" in log


@writable
def test_opted_out_or_in_lockstep_a_plant_lets_idle_cpus_halt(started_plant) -> None:
    for case in ("opted out", "lockstep"):
        plant, log = started_plant(case)
        assert not holds_request(plant.pid), case
        assert "idle CPUs" not in log, case


def test_a_refused_request_is_said_and_nothing_is_held(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("PIEZO_IDLE_POLL", raising=False)
    monkeypatch.setattr(realtime, "CPU_LATENCY_REQUEST", str(tmp_path / "absent"))
    request, notice = realtime.hold_cpus_awake("plant")
    assert request is None
    assert notice.startswith("idle CPUs may halt between samples") and "refused" in notice
    # not on the loop's critical path: nothing held, nothing said
    assert realtime.hold_cpus_awake("reference_generator") == (None, "")


def cpus_of_threads(pid: int) -> set[str]:
    """The Cpus_allowed_list of each thread of the process."""
    return {line.split(":", 1)[1].strip() for task in Path(f"/proc/{pid}/task").iterdir()
            for line in (task / "status").read_text().splitlines()
            if line.startswith("Cpus_allowed_list")}


several_cpus = pytest.mark.skipif(len(os.sched_getaffinity(0)) < 2, reason="one CPU here")


@several_cpus
def test_with_loop_cpu_auto_every_thread_of_a_real_time_plant_runs_on_the_last_cpu(
        started_plant) -> None:
    last = str(max(os.sched_getaffinity(0)))
    cases = {"loop cpu auto": {last}, "real time": None, "lockstep": None}  # unset, or lockstep
    for case, expected in cases.items():
        plant, log = started_plant(case)
        threads = cpus_of_threads(plant.pid)
        if expected is None:
            assert last not in threads, case  # the default list, e.g. 0-1
            assert "run on CPU" not in log, case
        else:
            assert threads == expected, case  # DDS's threads too, made before the call
            assert f"this node's threads run on CPU {last} (PIEZO_LOOP_CPU=auto)" in log


def test_loop_cpu_is_refused_unless_auto_off_or_a_cpu_of_the_process(
        monkeypatch: pytest.MonkeyPatch) -> None:
    allowed = os.sched_getaffinity(0)
    for value in ("9999", "x", "-1"):
        monkeypatch.setenv("PIEZO_LOOP_CPU", value)
        with pytest.raises(ValueError, match=f"PIEZO_LOOP_CPU must be auto, off or a CPU this"
                                             f" process may use .*got '{value}'"):
            realtime.share_loop_cpu("plant")
    # off, empty, or not a node of the sample -> command path: nothing changes, nothing said
    for value, executable in (("off", "plant"), ("", "controller"),
                              ("auto", "reference_generator"), ("auto", "recorder")):
        monkeypatch.setenv("PIEZO_LOOP_CPU", value)
        assert realtime.share_loop_cpu(executable) == ""
        assert os.sched_getaffinity(0) == allowed
