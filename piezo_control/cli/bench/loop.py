"""`piezo bench loop`: the real-time loop of three node processes over DDS, idle and beside a
busy process, with the package's executor and priority and with the default ones, and with an
outside subscriber and a recorder attached, three processes and composed (`loop`): rate, period
deviation, latency, stale samples, gaps between commands, CPU and memory of each node, the rate
the outside subscriber receives. measure_loop also serves the storm and join benchmarks, which
run something beside the loop."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import AbstractContextManager, ExitStack, contextmanager
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState

from piezo_control.cli.bench.common import (
    PERIOD,
    Case,
    bench_domain,
    chosen,
    cpu_times,
    environment,
    finish,
    package_realtime,
    priority,
)
from piezo_control.params.files import config_file
from piezo_control.ros.client import RosClient
from piezo_control.ros.processes import running
from piezo_control.ros.realtime import CPU_LATENCY_REQUEST

WARMUP = 2.0  # [s] of a running loop before the loop benchmark measures
QUIET = 5.0  # [s] of the loop measured before an activity, to compare with
JOIN = 3.0  # [s] between an activity's client joining the graph and the activity's start
STALL = 0.1  # [s] without commands after which the plant's watchdog applies 0 V


def cpu_seconds(pid: int) -> float:
    """CPU seconds the process has used (user and system)."""
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


def peak_rss_mb(pid: int) -> float:
    """The process's peak resident memory [MB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def loop_statistics(ticks: np.ndarray, arrivals: np.ndarray, start: float,
                    end: float) -> dict[str, Any]:
    """Rate, period deviation, latency and stale share of the samples taken in [start, end).

    Float64 commands carry no stamp, so each command is charged to the last sample taken before
    it arrived: the latency is that of the freshest possible pairing (a lower bound when the
    controller falls behind), and a sample is stale if no command came in the period after the
    previous one, which is what the plant's own stale count sees. (Counting commands against
    samples instead mispairs the whole run after a single lost message.)
    """
    inside = np.flatnonzero((ticks >= start) & (ticks < end))
    t = ticks[inside]
    in_window = np.count_nonzero((arrivals >= start) & (arrivals < end))
    charged = np.searchsorted(ticks, arrivals, side="right") - 1
    mine = (charged >= inside[0]) & (charged <= inside[-1])
    latency = arrivals[mine] - ticks[charged[mine]]
    stale = np.bincount(charged[charged >= 0], minlength=ticks.size)[inside[1:] - 1] == 0
    deviation = np.abs(np.diff(t) - PERIOD) * 1e3
    latency = latency * 1e3
    # Gaps between commands at the plant, whether the controller or the plant stalled: after
    # STALL the plant's watchdog applies 0 V.
    gaps = np.diff(np.sort(arrivals[(arrivals >= start) & (arrivals < end)]))
    return {"rate_hz": (t.size - 1) / (t[-1] - t[0]),
            "period_dev_p50_ms": float(np.percentile(deviation, 50)),
            "period_dev_p99_ms": float(np.percentile(deviation, 99)),
            "period_dev_max_ms": float(deviation.max()),
            "latency_p50_ms": float(np.percentile(latency, 50)),
            "latency_p99_ms": float(np.percentile(latency, 99)),
            "latency_max_ms": float(latency.max()),
            "stale_pct": 100.0 * float(np.mean(stale)),
            "longest_command_gap_ms": 1e3 * float(gaps.max(initial=0.0)),
            "stalls_over_100ms": int(np.count_nonzero(gaps >= STALL)),
            "commands_per_sample": in_window / t.size}


@contextmanager
def busy_processes(count: int) -> Iterator[None]:
    """``count`` processes that each keep a CPU busy at normal priority, for the block."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(count)]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def loop_nodes(params: list[str], timing: Path, composed: bool,
               record: Path | None) -> list[tuple[str, list[str]]]:
    """The node processes of a real-time loop, the plant writing its timing to ``timing``;
    ``record``: a recorder writes the loop's topics there (in the process when composed)."""
    plant = [*params, "-p", f"timing_output:={timing}"]
    if composed:
        return [("loop", [*plant, *(["-p", f"record:={record}"] if record else [])])]
    nodes = [("plant", plant), ("reference_generator", params), ("controller", params)]
    return nodes + ([("recorder", ["-p", f"output:={record}"])] if record else [])


@contextmanager
def outside_subscriber() -> Iterator[Callable[[float], dict[str, Any]]]:
    """A subscriber of /displacement in this process, at normal priority: run(seconds) spins it
    that long and gives the rate it received."""
    client, arrivals = RosClient("piezo_bench_outside"), []
    try:
        client.node.create_subscription(JointState, "/displacement",
                                        lambda data: arrivals.append(time.monotonic()), 10,
                                        raw=True)

        def run(seconds: float) -> dict[str, Any]:
            arrivals.clear()
            client.spin_for(seconds)
            return {"outside_rate_hz": len(arrivals) / seconds}

        yield run
    finally:
        client.close()


def measure_loop(duration: float, executor: str, busy: int, log_dir: Path,
                 realtime: bool = True,
                 activity: Callable[[], AbstractContextManager[Callable[[float], dict[str, Any]]]]
                 | None = None, composed: bool = False, record: bool = False,
                 idle_poll: bool = True, loop_cpu: str | None = None) -> dict[str, Any]:
    """One row of the loop benchmark: the loop run for ``duration`` seconds after its warm-up,
    beside ``busy`` busy processes (busy_processes); ``composed``: the `loop` process instead of
    three; ``record``: a recorder attached (in the process when composed); ``idle_poll``: False
    lets idle CPUs halt (PIEZO_IDLE_POLL=0, realtime.hold_cpus_awake); ``loop_cpu``: the
    PIEZO_LOOP_CPU of the nodes (realtime.share_loop_cpu), None: this process's.
    With ``activity``: the loop's figures of QUIET seconds (at most ``duration``) come as
    ``before_*``; then ``activity()`` is entered (a client joins the graph) and its first JOIN
    seconds come as ``join_*``; then the activity runs for the duration (its figures join the
    row) and the row's main figures are of that."""
    params = ["--params-file", str(config_file("px300_demo.yaml"))]
    loop_cpu = os.environ.get("PIEZO_LOOP_CPU", "") if loop_cpu is None else loop_cpu
    case = (f"{executor}_{int(realtime)}_{busy}_{int(composed)}_{int(record)}_{int(idle_poll)}"
            f"_{loop_cpu or 'any'}")
    timing = log_dir / f"timing_{case}.npz"
    nodes = loop_nodes(params, timing, composed, log_dir / f"bag_{case}" if record else None)
    domain = bench_domain()
    with busy_processes(busy), \
            environment(PIEZO_EXECUTOR=executor, PIEZO_REALTIME=str(int(realtime)),
                        PIEZO_IDLE_POLL=str(int(idle_poll)), PIEZO_LOOP_CPU=loop_cpu,
                        ROS_DOMAIN_ID=domain), \
            running(nodes, log_dir=log_dir) as processes:
        # Started once a sample comes, not on the graph's counts, which can still hold the
        # previous case's endpoints; the plant samples once a command has come.
        client, samples = RosClient("piezo_bench"), []
        try:
            client.node.create_subscription(JointState, "/displacement", samples.append, 10)
            if not client.spin_until(lambda: len(samples) > 0, 60.0):
                raise RuntimeError(f"loop did not start; see {log_dir}")
        finally:
            client.close()
        time.sleep(WARMUP)
        with ExitStack() as stack:
            quiet_start = time.monotonic()
            if activity is not None:
                time.sleep(min(QUIET, duration))
            join_start = time.monotonic()
            run = None if activity is None else stack.enter_context(activity())
            if run is not None:
                time.sleep(max(0.0, join_start + JOIN - time.monotonic()))
            load_average = os.getloadavg()[0]
            cpu0 = [cpu_seconds(p.pid) for p in processes]
            steal0, total0 = cpu_times()
            start = time.monotonic()
            extra = {} if run is None else run(duration)
            time.sleep(max(0.0, start + duration - time.monotonic()))
            end = time.monotonic()
            steal1, total1 = cpu_times()
            cpu = [(cpu_seconds(p.pid) - c) / (end - start) for p, c in zip(processes, cpu0)]
            rss = [peak_rss_mb(p.pid) for p in processes]
    data = np.load(timing)
    row: dict[str, Any] = {"executor": executor, "realtime": realtime,
                           "load": f"{busy} core{'s' * (busy > 1)} busy" if busy else "idle",
                           "nodes": "composed (loop)" if composed else "three processes",
                           "recorder": record,
                           "idle_cpus_poll": idle_poll and os.access(CPU_LATENCY_REQUEST, os.W_OK),
                           "loop_cpu": loop_cpu or "any"}
    row.update(loop_statistics(data["ticks"], data["arrivals"], start, end))
    if activity is not None:
        for window, (first, last) in (("before", (quiet_start, join_start)),
                                      ("join", (join_start, start))):
            figures = loop_statistics(data["ticks"], data["arrivals"], first, last)
            row.update({f"{window}_{key}": figures[key] for key in ("stale_pct", "latency_p99_ms")})
        row.update(extra)
    for (name, _), share, peak in zip(nodes, cpu, rss):
        row[f"cpu_{name}_pct"] = 100.0 * share
        row[f"rss_{name}_mb"] = peak
    # What the figures depend on besides the loop: other work, and (in a virtual machine) the
    # time the host gave the vCPUs to others.
    row["load_average"] = load_average
    row["steal_pct"] = 100.0 * (steal1 - steal0) / max(total1 - total0, 1)
    return row


def run(args: argparse.Namespace) -> int:
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_loop_"))
    # The package's way, then the naive way: the default executor at normal priority.
    realtime = package_realtime()
    cases: list[Case] = []
    for executor, fifo in (("events", realtime), ("single", False)):
        for busy in (0, 1):
            cases.append((f"{executor} executor, {priority(fifo)},"
                          f" {'under load' if busy else 'idle'}",
                          partial(measure_loop, args.duration, executor, busy, log_dir, fifo)))
    # What a user attaches: ros2 topic echo and a recorder, beside each way to run the loop.
    for composed in (False, True):
        for fifo in sorted({False, realtime}):
            cases.append((f"{'composed' if composed else 'three processes'}, {priority(fifo)},"
                          " outside subscriber and recorder",
                          partial(measure_loop, args.duration, "events", 0, log_dir, fifo,
                                  outside_subscriber, composed, record=True)))
    # ... and the same with the CPUs left to halt when idle: what keeping them polling buys
    cases.append(("three processes, normal priority, idle CPUs may halt (PIEZO_IDLE_POLL=0),"
                  " outside subscriber and recorder",
                  partial(measure_loop, args.duration, "events", 0, log_dir, False,
                          outside_subscriber, False, record=True, idle_poll=False)))
    # ... and with plant and controller on one CPU: what that buys where a host stops vCPUs
    cases.append(("three processes, normal priority, plant and controller on one CPU"
                  " (PIEZO_LOOP_CPU=auto), outside subscriber and recorder",
                  partial(measure_loop, args.duration, "events", 0, log_dir, False,
                          outside_subscriber, False, record=True, loop_cpu="auto")))
    rows = []
    for description, measure in chosen(cases, args.case):
        print(f"loop: {description}, {args.duration:g} s ...", flush=True)
        rows.append(measure())
    targets = {"rate_hz": ">= 999", "stale_pct": "<= 0.1 (<= 1 under load; composed <= 0.01)",
               "latency_p99_ms": "<= 0.5 (composed <= 0.2)", "period_dev_p99_ms": "<= 0.1",
               "outside_rate_hz": ">= 999"}
    return finish("loop", rows, args.json, targets=targets, logs=str(log_dir))
