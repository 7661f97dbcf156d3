"""`piezo bench lockstep`: how much faster than real time a lockstep run goes through the nodes:
composed (`lockstep_loop`, the nodes handing samples over in memory) or in three processes,
recorded or not, against the default executor and against new processes per run. Each row also
gives its speed as a share of the offline core's, measured first in the same run, which carries
to another machine better than a multiple of real time. `piezo run loop` as a user runs it is
also timed as a whole process: a 30 s and a 5 s episode (whatever ``--duration``), 25 s of sim
time over the difference of the two processes' wall times (the median of five pairs)."""

from __future__ import annotations

import argparse
import re
import subprocess
import tempfile
import time
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.cli.bench.common import Case, chosen, demo_scenario, environment, finish, timed
from piezo_control.params.files import config_file
from piezo_control.ros.processes import node_command, write_params_file
from piezo_control.ros.session import LockstepSession, node_parameters

UNRECORDED = "composed (lockstep_loop) alone, nothing recorded"


def lockstep_row(label: str, scene: Scenario, executor: str, session_per_run: bool,
                 composed: bool = True) -> dict[str, Any]:
    """One lockstep run; its x real time (the plant's episode) and the wall time around it:
    the parameter calls and the recorder's bag switch of a session, or with a session per
    run, also the processes' start-up, the warm-up and the shutdown."""
    log_dir = Path(tempfile.mkdtemp(prefix=f"piezo_bench_lockstep_{executor}_"))
    with environment(PIEZO_EXECUTOR=executor):
        started = time.monotonic()
        with LockstepSession(scene, log_dir, composed=composed) as session:
            if not session_per_run:
                started = time.monotonic()
            try:
                session.run(scene, log_dir / "bag")
            except RuntimeError as error:  # timeouts: reported in the table, not fatal here
                print(f"{label}: {error}", flush=True)
            ran = time.monotonic()
            summary = session.summary
        wall = (time.monotonic() if session_per_run else ran) - started
    assert summary is not None  # run() raises before the episode's end otherwise
    return {"way": label, "sim_s": scene.duration, "episode_wall_s": summary.wall_time,
            "x_real_time": scene.duration / summary.wall_time, "timeouts": summary.timeouts,
            "overhead_per_run_s": wall - summary.wall_time}


def unrecorded_lockstep_row(scene: Scenario) -> dict[str, Any]:
    """One episode of lockstep_loop alone (no recorder, no session): what recording costs."""
    values = node_parameters(scene)
    values["plant"].update(lockstep_start="on_peers", lockstep_subscribers=1)
    params = write_params_file(
        Path(tempfile.mkdtemp(prefix="piezo_bench_lockstep_")) / "parameters.yaml", values)
    started = time.monotonic()
    result = subprocess.run(node_command("lockstep_loop", ["--params-file", str(params)]),
                            capture_output=True, text=True, stdin=subprocess.DEVNULL,
                            timeout=120 + 100 * scene.duration)
    wall = time.monotonic() - started
    found = re.search(r"lockstep: (\d+) samples, (\d+) timeouts, ([0-9.]+) s", result.stdout)
    if result.returncode != 0 or found is None:
        raise RuntimeError(f"lockstep_loop failed ({result.returncode}): {result.stderr[-2000:]}")
    episode = float(found[3])
    return {"way": UNRECORDED, "sim_s": scene.duration,
            "episode_wall_s": episode, "x_real_time": scene.duration / episode,
            "timeouts": int(found[2]), "overhead_per_run_s": wall - episode}


# [s] sim time of the two episodes whose wall times' difference is a whole process's speed:
# what starts and ends a process cancels out, what a sample costs in it stays
WHOLE_PROCESS_EPISODES = (5.0, 30.0)
# pairs of them, in turn: a process's start varies by tenths of a second (a 25 s episode is
# about half a second), so the figure is the median of the pairs' differences
WHOLE_PROCESS_PAIRS = 5


def user_loop_process(duration: float, record: bool) -> dict[str, float]:
    """One `piezo run loop` in lockstep as a user runs it: the demo's parameter file, a
    lockstep_duration of ``duration`` [s], the plant exiting after the episode; ``record``:
    ``-p record:=DIR``. The wall time of its episode, of the process from its start to its
    exit, and of the start (to sim time 0)."""
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_lockstep_user_"))
    ros_args = ["--params-file", str(config_file("px300_demo.yaml")), "-p",
                "clock_mode:=lockstep", "-p", "use_sim_time:=true", "-p",
                f"lockstep_duration:={duration:g}",
                *(["-p", f"record:={log_dir / 'bag'}"] if record else [])]
    started = time.time()
    result = subprocess.run(node_command("loop", ros_args), capture_output=True, text=True,
                            stdin=subprocess.DEVNULL, timeout=120 + 100 * duration)
    wall = time.time() - started
    found = re.search(r"lockstep: (\d+) samples, (\d+) timeouts, ([0-9.]+) s", result.stdout)
    begun = re.search(r"\[(\d+\.\d+)\] \[plant\]: lockstep: peers matched",
                      result.stdout + result.stderr)
    if result.returncode != 0 or found is None or begun is None:
        raise RuntimeError(f"loop failed ({result.returncode}): {result.stderr[-2000:]}")
    return {"episode_s": float(found[3]), "timeouts": int(found[2]), "process_s": wall,
            "start_s": float(begun[1]) - started}


def user_loop_row(record: bool) -> dict[str, Any]:
    """`piezo run loop` in lockstep as a user runs it, WHOLE_PROCESS_PAIRS times each of
    WHOLE_PROCESS_EPISODES in turn: the longer one's speed in its episode (steady state), its
    start and end (medians); and the speed as a whole process, the difference of the two
    episodes' sim time over the median difference of the processes' wall times."""
    pairs = [[user_loop_process(duration, record) for duration in WHOLE_PROCESS_EPISODES]
             for _ in range(WHOLE_PROCESS_PAIRS)]
    longs = [long for _, long in pairs]

    def median(key: str) -> float:
        return float(np.median([long[key] for long in longs]))

    sim_s = WHOLE_PROCESS_EPISODES[1]
    extra_wall = np.median([long["process_s"] - short["process_s"] for short, long in pairs])
    return {"way": f"`piezo run loop`, lockstep_duration{', -p record:=DIR' if record else ''}",
            "sim_s": sim_s, "episode_wall_s": median("episode_s"),
            "x_real_time": sim_s / median("episode_s"),
            "timeouts": sum(run["timeouts"] for pair in pairs for run in pair),
            "process_wall_s": median("process_s"),
            "process_x_real_time": (sim_s - WHOLE_PROCESS_EPISODES[0]) / float(extra_wall),
            "start_s": median("start_s"),
            "end_s": median("process_s") - median("start_s") - median("episode_s")}


def offline_x_real_time(scene: Scenario) -> float:
    """The offline core's speed on the same loop, in wall time as the episodes are (compiled
    first: the first call loads numba's cache)."""
    simulate(demo_scenario(0.01))
    return scene.duration / timed(lambda: simulate(scene), 3)[1]


def run(args: argparse.Namespace) -> int:
    scene = demo_scenario(args.duration)
    core = offline_x_real_time(scene)

    def in_session(label: str, executor: str, session_per_run: bool, composed: bool = True,
                 ) -> Case:
        return label, partial(lockstep_row, label, scene, executor, session_per_run, composed)

    cases: list[tuple[Case, str]] = [
        (in_session("composed (lockstep_loop) + recorder in the process, one session", "events",
                  False), ">= 20x, >= 2 % of the core"),
        (in_session("three node processes + recorder, one session", "events", False, False),
         ">= 1x"),
        ((UNRECORDED, partial(unrecorded_lockstep_row, scene)), ">= 50x"),
        (("`piezo run loop` as a user runs it, alone", partial(user_loop_row, False)),
         ">= 50x as a whole process"),
        (("`piezo run loop` as a user runs it, -p record:=DIR",
          partial(user_loop_row, True)), ">= 20x as a whole process"),
        (in_session("naive: SingleThreadedExecutor, three processes", "single", False, False),
         "-"),
        (in_session("naive: new processes per run", "events", True), "-")]
    targets = {case[0]: target for case, target in cases}
    rows = [{**measure(), "target": targets[label]}
            for label, measure in chosen([case for case, _ in cases], args.case)]
    for row in rows:
        row["share_of_core_pct"] = 100.0 * row["x_real_time"] / core
    return finish("lockstep", rows, args.json, offline_core_x_real_time=core)
