"""PIEZO_REALTIME=1 PIEZO_IDLE_POLL=1's idle pollers (realtime.start_idle_pollers), for real: a
plant started with them keeps one SCHED_IDLE busy loop per CPU, a lockstep plant or one without
PIEZO_IDLE_POLL=1 none, and none outlives its node, not even a node killed with SIGKILL (a
leftover would hold a CPU at 100 % for good)."""

from __future__ import annotations

import os
import signal
import time
from pathlib import Path

import pytest
from ros_helpers import ROOT

POLL = 0.05  # [s]
START_TIMEOUT = 30.0  # [s] a node's start (imports) on a loaded machine
PARAMS = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]

pytestmark = pytest.mark.skipif(not hasattr(os, "SCHED_IDLE"), reason="Linux scheduling only")


def children(pid: int) -> list[int]:
    path = Path(f"/proc/{pid}/task/{pid}/children")
    return [int(c) for c in path.read_text().split()] if path.exists() else []


def alive(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().split()[2] != "Z"
    except FileNotFoundError:
        return False


def wait_for(condition: object, timeout: float) -> bool:
    end = time.monotonic() + timeout
    while time.monotonic() < end:
        if condition():
            return True
        time.sleep(POLL)
    return condition()


def start_plant(env: dict[str, str], tmp_path: Path, *extra: str) -> object:
    from piezo_control.ros.processes import start_node

    return start_node("plant", [*PARAMS, *extra], env, tmp_path / "plant.log")


def test_realtime_plant_keeps_one_idle_poller_per_cpu_which_die_with_it(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    plant = start_plant(dict(ros_env, PIEZO_REALTIME="1", PIEZO_IDLE_POLL="1"), tmp_path)
    try:
        cpus = os.cpu_count() or 1
        assert wait_for(lambda: len(children(plant.pid)) == cpus, START_TIMEOUT), \
            (tmp_path / "plant.log").read_text()
        pollers = children(plant.pid)
        # each sets its policy first thing, once its interpreter is up
        assert wait_for(lambda: all(os.sched_getscheduler(pid) == os.SCHED_IDLE
                                    for pid in pollers), START_TIMEOUT)
        plant.send_signal(signal.SIGKILL)
        plant.wait()
        # PR_SET_PDEATHSIG: the kernel kills them with the node, which ran no clean-up
        assert wait_for(lambda: not any(map(alive, pollers)), 10.0)
    finally:
        if plant.poll() is None:
            plant.kill()
            plant.wait()


def test_without_realtime_or_in_lockstep_a_plant_starts_no_pollers(
        ros_env: dict[str, str], tmp_path: Path) -> None:
    from piezo_control.ros.processes import stop

    cases = {"normal": (dict(ros_env, PIEZO_IDLE_POLL="1"), ()),
             "not opted in": (dict(ros_env, PIEZO_REALTIME="1"), ()),
             "opted out": (dict(ros_env, PIEZO_REALTIME="1", PIEZO_IDLE_POLL="0"), ()),
             "lockstep": (dict(ros_env, PIEZO_REALTIME="1", PIEZO_IDLE_POLL="1"),
                          ("-p", "clock_mode:=lockstep"))}
    for case, (env, extra) in cases.items():
        plant = start_plant(env, tmp_path, *extra)
        try:
            # Started: it logs before it waits for a controller (or, in lockstep, its peers).
            log = tmp_path / "plant.log"
            assert wait_for(lambda: "waiting for" in log.read_text(), START_TIMEOUT), case
            assert children(plant.pid) == [], case
        finally:
            stop(plant)
