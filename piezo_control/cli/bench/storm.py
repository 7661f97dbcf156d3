"""`piezo bench storm`: the loop during a parameter storm, atomic sets of the controller's gains
at STORM_RATE a second from a process that only sends them (docs/safety.md)."""

from __future__ import annotations

import argparse
import math
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

import numpy as np
from rcl_interfaces.msg import Parameter
from rcl_interfaces.srv import SetParametersAtomically
from rclpy.qos import qos_profile_parameters
from sensor_msgs.msg import JointState

from piezo_control.cli.bench.common import (
    Case,
    bench_domain,
    chosen,
    environment,
    finish,
    package_realtime,
    priority,
)
from piezo_control.cli.bench.loop import WARMUP, loop_nodes, loop_statistics, measure_loop
from piezo_control.params.files import config_file
from piezo_control.ros.client import RosClient, to_parameter_value
from piezo_control.ros.processes import running

STORM_RATE = 200.0  # [1/s] atomic parameter sets: the storm the loop must ride out
STORM_FACTORS = (0.5, 0.75, 1.0, 1.25)  # the storm's kp values, times the running kp
ANSWERS_TIMEOUT = 30.0  # [s] after the last set, for the answers of a controller behind
# quiet windows and storm windows in turn, so that a loaded machine's drift falls on both
COST_ROUNDS = 4


class ParameterStorm:
    """A parameter storm on a running /controller: atomic sets of (kp, ki = R kp), kp
    cycling through STORM_FACTORS of its value (R: the current ki / kp, so every set is one
    pair of a known ratio and a torn one shows). For `piezo bench storm` and test_ros_faults."""

    def __init__(self, client: RosClient) -> None:
        self.client = client
        self.original = client.get_parameters("/controller", ["kp", "ki"])
        self.ratio = float(self.original["ki"]) / float(self.original["kp"])
        self.kps = [float(self.original["kp"]) * f for f in STORM_FACTORS]
        # made once: a request's messages cost the client's process more than sending it, and
        # that process shares the loop's CPUs (a set is serialized as it is sent)
        self.requests = [SetParametersAtomically.Request(parameters=[
            Parameter(name="kp", value=to_parameter_value(kp)),
            Parameter(name="ki", value=to_parameter_value(self.ratio * kp))]) for kp in self.kps]
        # its replies kept as the services keep their requests (rclpy's parameter QoS, depth
        # 1000): the default depth of 10 drops replies a busy client has not taken yet
        self.service = client.node.create_client(SetParametersAtomically,
                                                 "/controller/set_parameters_atomically",
                                                 qos_profile=qos_profile_parameters)
        if not client.spin_until(self.service.service_is_ready, 10.0):
            raise RuntimeError("/controller/set_parameters_atomically is not available")

    def send(self, total: int, rate: float = STORM_RATE,
             answered: Callable[[float], None] | None = None) -> list[Any]:
        """``total`` sets at ``rate`` a second, spinning between them; their futures.
        ``answered`` gets each answer's round trip [s] as it comes."""
        futures: list[Any] = []
        start = time.monotonic()
        while (k := len(futures)) < total:
            due = start + k / rate
            if time.monotonic() < due:
                self.client.spin_once(min(due - time.monotonic(), 0.005))
                continue
            sent = time.monotonic()
            futures.append(self.service.call_async(self.requests[k % len(self.requests)]))
            if answered is not None:
                futures[-1].add_done_callback(
                    lambda _, sent=sent: answered(time.monotonic() - sent))
        return futures

    def close(self) -> None:
        """The gains put back as they were."""
        self.client.set_or_raise("/controller", self.original)
        self.client.node.destroy_client(self.service)


@contextmanager
def parameter_storm(rate: float = STORM_RATE, outside: bool = False
                    ) -> Iterator[Callable[[float], dict[str, Any]]]:
    """A ParameterStorm's client, joined to the graph for the block; ``run(duration)`` sends
    ``rate`` sets a second for ``duration`` seconds. Its figures: sets sent and answered, and
    the round trip of each answer; ``outside``: the client also subscribes /displacement (as
    ``ros2 topic echo`` would), and the rate it received comes as ``outside_rate_hz``."""
    client, arrivals = RosClient("piezo_bench_storm"), []
    try:
        storm = ParameterStorm(client)
        if outside:
            client.node.create_subscription(JointState, "/displacement",
                                            lambda data: arrivals.append(time.monotonic()),
                                            10, raw=True)

        def run(duration: float) -> dict[str, Any]:
            total, round_trips = round(duration * rate), []
            arrivals.clear()
            start = time.monotonic()
            storm.send(total, rate, answered=round_trips.append)
            received = len(arrivals) / (time.monotonic() - start)
            client.spin_until(lambda: len(round_trips) == total, ANSWERS_TIMEOUT)
            storm.close()
            rtt = np.array(round_trips) * 1e3
            return {"sets": total, "answered": len(round_trips),
                    "set_rtt_p50_ms": float(np.percentile(rtt, 50)) if rtt.size else math.nan,
                    "set_rtt_p99_ms": float(np.percentile(rtt, 99)) if rtt.size else math.nan,
                    **({"outside_rate_hz": received} if outside else {})}

        yield run
    finally:
        client.close()


def main_thread_seconds(pid: int) -> float:
    """CPU seconds the process's main thread has run (its schedstat, in nanoseconds)."""
    return int(Path(f"/proc/{pid}/task/{pid}/schedstat").read_text().split()[0]) * 1e-9


def measure_cost_per_set(duration: float, log_dir: Path) -> dict[str, Any]:
    """What one set costs the controller's main thread, the one that runs its loop: the loop's
    three processes at normal priority, COST_ROUNDS quiet windows of ``duration`` /
    COST_ROUNDS s and as many of STORM_RATE sets a second, in turn; the storm windows' CPU
    less the quiet windows' rate over their length, per set answered. The plant's stale share
    of both windows beside it."""
    timing = log_dir / "timing_cost_per_set.npz"
    nodes = loop_nodes(["--params-file", str(config_file("px300_demo.yaml"))], timing, False,
                       None)
    domain = bench_domain()
    window, windows = duration / COST_ROUNDS, {"quiet": [], "storm": []}
    answered = 0
    with environment(PIEZO_EXECUTOR="events", PIEZO_REALTIME="0", ROS_DOMAIN_ID=domain), \
            running(nodes, log_dir=log_dir) as processes:
        client, samples = RosClient("piezo_bench_storm"), []
        try:
            started = client.node.create_subscription(JointState, "/displacement",
                                                      samples.append, 10, raw=True)
            if not client.spin_until(lambda: len(samples) > 0, 60.0):
                raise RuntimeError(f"loop did not start; see {log_dir}")
            client.node.destroy_subscription(started)  # no 1 kHz topic in this process
            time.sleep(WARMUP)
            storm, controller = ParameterStorm(client), processes[-1].pid
            for _ in range(COST_ROUNDS):
                for name in windows:
                    start, cpu = time.monotonic(), main_thread_seconds(controller)
                    if name == "quiet":
                        client.spin_for(window)
                    else:
                        futures = storm.send(round(window * STORM_RATE))
                        client.spin_until(lambda: all(f.done() for f in futures),
                                          ANSWERS_TIMEOUT)
                        answered += sum(f.result() is not None for f in futures)
                    windows[name].append((start, time.monotonic(),
                                          main_thread_seconds(controller) - cpu))
            storm.close()
            load_average = os.getloadavg()[0]
        finally:
            client.close()
    data = np.load(timing)
    row: dict[str, Any] = {}
    for name, spans in windows.items():
        seconds = sum(end - start for start, end, _ in spans)
        row[f"{name}_s"], row[f"{name}_main_cpu_s"] = seconds, sum(c for _, _, c in spans)
        row[f"{name}_stale_pct"] = sum(
            loop_statistics(data["ticks"], data["arrivals"], start, end)["stale_pct"]
            * (end - start) for start, end, _ in spans) / seconds
    quiet_rate = row["quiet_main_cpu_s"] / row["quiet_s"]
    row["sets_answered"] = answered
    row["main_thread_us_per_set"] = 1e6 * (
        row["storm_main_cpu_s"] - quiet_rate * row["storm_s"]) / max(answered, 1)
    row["quiet_main_thread_pct"] = 100.0 * quiet_rate
    row["load_average"] = load_average
    return row


def run(args: argparse.Namespace) -> int:
    """The loop (as the loop benchmark's idle rows) during a parameter storm of STORM_RATE
    atomic sets a second; this process only sends the sets, so the loop's figures are the
    storm's."""
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_storm_"))
    realtime = package_realtime()
    cases: list[Case] = [
        (f"{executor} executor, {priority(fifo)}",
         partial(measure_loop, args.duration, executor, 0, log_dir, fifo,
                 activity=parameter_storm))
        for executor, fifo in (("events", realtime), ("single", False))]
    # What a user attaches beside the storm: ros2 topic echo and a recorder
    cases.append(("events executor, normal priority, outside subscriber and recorder",
                  partial(measure_loop, args.duration, "events", 0, log_dir, False,
                          activity=partial(parameter_storm, outside=True), record=True,
                          loop_cpu="off")))
    cases.append(("events executor, normal priority, plant and controller on one CPU"
                  " (PIEZO_LOOP_CPU=auto)",
                  partial(measure_loop, args.duration, "events", 0, log_dir, False,
                          activity=parameter_storm, loop_cpu="auto")))
    # What one set costs the controller's loop thread (its per-thread CPU time)
    cases.append(("controller main thread per set, normal priority",
                  partial(measure_cost_per_set, args.duration, log_dir)))
    rows = []
    for description, measure in chosen(cases, args.case):
        print(f"storm: {description}, {STORM_RATE:g} sets/s for {args.duration:g} s ...",
              flush=True)
        rows.append(measure())
    return finish("storm", rows, args.json, targets={"stale_pct": "<= 0.5"}, logs=str(log_dir))
