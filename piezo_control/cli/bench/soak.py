"""`piezo bench soak`: the loop for many minutes of real time (three node processes and a
recorder, normal priority, any CPU) under a steady storm of SOAK_RATE atomic sets a second of
the controller's gains: each node's resident memory and the plant's stale share minute by
minute, every set answered, and at the end the bag: every sample the plant published is in it
but for the ticks the plant skipped, which it counts."""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from diagnostic_msgs.msg import DiagnosticArray

from piezo_control.bags import cdr
from piezo_control.bags.reader import read_bag
from piezo_control.cli.bench.common import PERIOD, bench_domain, environment, finish
from piezo_control.cli.bench.storm import ParameterStorm
from piezo_control.params.files import config_file
from piezo_control.ros.client import RosClient
from piezo_control.ros.executor import MAX_LAG
from piezo_control.ros.processes import running, stop

SOAK_RATE = 20.0  # [1/s] atomic parameter sets during the soak
MINUTE = 60.0  # [s]
WARMUP = 5.0  # [s] of the running loop before the first minute


def rss_mb(pid: int) -> float:
    """The process's resident memory now [MB]."""
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


class PlantCounts:
    """The plant's latest /diagnostics counters."""

    def __init__(self, client: RosClient) -> None:
        self.latest: dict[str, int] = {}
        client.node.create_subscription(DiagnosticArray, "/diagnostics", self._receive, 100)

    def _receive(self, msg: DiagnosticArray) -> None:
        for status in msg.status:
            if status.name == "/plant":
                self.latest = {kv.key: int(kv.value) for kv in status.values
                               if kv.value.isdigit()}


def bag_losses(bag: Path) -> dict[str, int]:
    """The displacement samples of the bag: how many, how many missing in gaps shorter than
    MAX_LAG periods (lost), and in longer ones (ticks the plant skipped: its DeadlineLoop skips
    MAX_LAG or more at once)."""
    stamps = np.sort(np.array([cdr.parse_stamp(data) for _, _, _, data
                               in read_bag(bag, ["/displacement"])], dtype=np.int64))
    gaps = np.round(np.diff(stamps) * 1e-9 / PERIOD).astype(np.int64) - 1
    return {"bag_samples": int(stamps.size),
            "bag_lost": int(np.sum(gaps[(gaps > 0) & (gaps < MAX_LAG)])),
            "bag_skipped": int(np.sum(gaps[gaps >= MAX_LAG]))}


def run(args: argparse.Namespace) -> int:
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_soak_"))
    params = ["--params-file", str(config_file("px300_demo.yaml"))]
    bag = log_dir / "bag"
    nodes = [("recorder", ["-p", f"output:={bag}"]), ("reference_generator", params),
             ("controller", params), ("plant", params)]
    domain = bench_domain()
    rows: list[dict[str, Any]] = []
    with environment(ROS_DOMAIN_ID=domain, PIEZO_REALTIME="0", PIEZO_LOOP_CPU="off"), \
            running(nodes, log_dir=log_dir) as processes:
        client = RosClient("piezo_bench_soak")
        try:
            plant = PlantCounts(client)
            if not client.spin_until(lambda: plant.latest.get("steps", 0) > 0, 60.0):
                raise RuntimeError(f"loop did not start; see {log_dir}")
            client.spin_for(WARMUP)
            storm = ParameterStorm(client)
            for minute in range(1, args.minutes + 1):
                before = dict(plant.latest)
                futures = storm.send(round(MINUTE * SOAK_RATE), SOAK_RATE)
                client.spin_until(lambda: all(f.done() for f in futures), 5.0)
                after = plant.latest
                steps = after["steps"] - before["steps"]
                row = {"minute": minute, "steps": steps,
                       "stale_pct": 100.0 * (after["stale"] - before["stale"]) / max(steps, 1),
                       "skipped_ticks": after["skipped_ticks"] - before["skipped_ticks"],
                       "command_timeouts": after["command_timeouts"] - before["command_timeouts"],
                       "sets": len(futures), "answered": sum(f.done() for f in futures),
                       "accepted": sum(bool(f.done() and f.result().result.successful)
                                       for f in futures)}
                row.update({f"rss_{name}_mb": rss_mb(p.pid)
                            for (name, _), p in zip(nodes, processes)})
                row["load_average"] = os.getloadavg()[0]
                rows.append(row)
                print(f"soak: {row}", flush=True)
            storm.close()
            skipped = plant.latest["skipped_ticks"]
        finally:
            client.close()
        stop(processes[3])  # the plant first: the recorder then has every sample it sent
        time.sleep(1.0)
    summary: dict[str, Any] = {"minutes": len(rows), "sets_per_s": SOAK_RATE,
                               "every_set_answered": all(r["answered"] == r["sets"] for r in rows),
                               "stale_pct_max": max(r["stale_pct"] for r in rows),
                               "plant_skipped_ticks": skipped, **bag_losses(bag)}
    for name, _ in nodes:
        first, last = rows[0][f"rss_{name}_mb"], rows[-1][f"rss_{name}_mb"]
        summary[f"rss_{name}_growth_mb"] = last - first
    print(f"\nsummary: {summary}")
    return finish("soak", rows, args.json, summary=summary, logs=str(log_dir),
                  targets={"rss growth": "flat after the first minute", "bag_lost": "0"})
