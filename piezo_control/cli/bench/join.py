"""`piezo bench join`: the loop while tools join the graph again and again beside busy
processes, with the nodes over UDP (their own transport) and over Fast DDS's shared memory."""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from functools import partial
from pathlib import Path
from typing import Any

from piezo_control.cli.bench.common import Case, chosen, environment, finish, package_realtime
from piezo_control.cli.bench.loop import measure_loop
from piezo_control.ros.client import RosClient

JOIN_STAY = 3.0  # [s] a joining client stays, then 1 s until the next one
JOIN_HOGS = 2  # normal-priority busy processes beside the loop


@contextmanager
def repeated_joins() -> Iterator[Callable[[float], dict[str, Any]]]:
    """Clients that join the graph one after another, each on a context (a participant) of its
    own as a tool's process would: it reads two of /controller's parameters, stays JOIN_STAY
    seconds and leaves. ``run(duration)`` keeps that up for ``duration`` seconds."""
    def run(duration: float) -> dict[str, Any]:
        end, joins = time.monotonic() + duration, 0
        while time.monotonic() < end - JOIN_STAY - 1.0:
            client = RosClient("piezo_bench_join", domain_id=int(os.environ["ROS_DOMAIN_ID"]))
            try:
                client.get_parameters("/controller", ["kp", "ki"])
                client.spin_for(JOIN_STAY)
            finally:
                client.close()
            joins += 1
            time.sleep(1.0)
        return {"joins": joins}

    yield run


def run(args: argparse.Namespace) -> int:
    """The loop while tools join the graph again and again, with JOIN_HOGS busy processes
    loading the machine: stretches of loop.STALL without commands at the plant (whose watchdog
    applies 0 V then), with the nodes' own transport (UDP) and with Fast DDS's default shared
    memory."""
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_join_"))
    realtime = package_realtime()

    def measure(label: str, transport: dict[str, str]) -> dict[str, Any]:
        with environment(**transport):
            return {"transport": label, **measure_loop(args.duration, "events", JOIN_HOGS,
                                                       log_dir, realtime,
                                                       activity=repeated_joins)}

    cases: list[Case] = [
        (label, partial(measure, label, transport))
        for label, transport in (("UDP (the nodes' own)", {}),
                                 ("shared memory (Fast DDS's default)",
                                  {"FASTDDS_BUILTIN_TRANSPORTS": "DEFAULT"}))]
    rows = []
    for label, measure_case in chosen(cases, args.case):
        print(f"join: nodes over {label}, {JOIN_HOGS} busy processes, {args.duration:g} s ...",
              flush=True)
        rows.append(measure_case())
    return finish("join", rows, args.json, targets={"stalls_over_100ms": "0"},
                  logs=str(log_dir))
