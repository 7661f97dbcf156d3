"""`piezo bench restart`: the controller killed (SIGKILL) and restarted again and again into a
running plant holding a constant 50 um (PI, as test_ros_faults): from the restart to the first
sample that carries the reference, and from there, in plant time, to tracking within 5 %."""

from __future__ import annotations

import argparse
import os
import signal
import tempfile
import time
from pathlib import Path
from typing import Any

import numpy as np
from sensor_msgs.msg import JointState

from piezo_control.bags import cdr
from piezo_control.cli.bench.common import PERIOD, bench_domain, environment, finish
from piezo_control.params.files import config_file
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.ros.client import RosClient
from piezo_control.ros.executor import MAX_LAG
from piezo_control.ros.processes import running, start_node

HOLD = 50e-6  # [m] the constant reference
BAND = 0.05  # tracking: |error| within this share of HOLD
DEAD = 1.0  # [s] between the kill and the restart: the plant's watchdog has put the stage at 0 V
LINK_TIMEOUT = 30.0  # [s] for the new controller's first sample with the reference
AFTER = 0.5  # [s] of samples taken after that one
TARGET = 0.2  # [s] of plant time: the restart's claim
CONTROLLER = ("-p", "mode:=pi", "-p", "feedforward:=none", "-p", "learning:=none")
_REFERENCE, _ERROR = STATE_FIELDS.index("reference"), STATE_FIELDS.index("error")


def plant_time(stamps: np.ndarray) -> float:
    """[s] of plant time across these sample stamps: their span less the ticks the plant skipped
    (a gap of over MAX_LAG periods), in which its stage stood still."""
    gaps = np.round(np.diff(stamps) / PERIOD)
    return float(np.sum(np.where(gaps > MAX_LAG, 1.0, gaps))) * PERIOD


def run(args: argparse.Namespace) -> int:
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_restart_"))
    params = ["--params-file", str(config_file("px300_demo.yaml"))]
    nodes = [("plant", params),
             ("reference_generator", [*params, "-p", "waveform:=constant", "-p",
                                      f"offset:={HOLD}"]),
             ("controller", [*params, *CONTROLLER])]
    domain = bench_domain()
    rows: list[dict[str, Any]] = []
    with environment(ROS_DOMAIN_ID=domain), running(nodes, log_dir=log_dir) as processes:
        client, state = RosClient("piezo_bench_restart"), []

        def receive(data: bytes) -> None:
            stamp_ns, _, values = cdr.parse_joint_state(data)
            state.append((stamp_ns * 1e-9, values[_REFERENCE], values[_ERROR]))

        try:
            client.node.create_subscription(JointState, "/controller_state", receive, 1000,
                                            raw=True)
            if not client.spin_until(lambda: len(state) > 1000, 60.0):
                raise RuntimeError(f"loop did not start; see {log_dir}")
            for k in range(args.restarts):
                processes[2].send_signal(signal.SIGKILL)
                processes[2].wait()
                client.spin_for(DEAD)
                state.clear()
                restarted = time.monotonic()
                processes[2] = start_node("controller", nodes[2][1], None,
                                          log_dir / f"restart_{k}_controller.log")
                if not client.spin_until(lambda: any(abs(r - HOLD) < 1e-12
                                                     for _, r, _ in state[-50:]), LINK_TIMEOUT):
                    raise RuntimeError(f"restart {k}: no reference in {LINK_TIMEOUT} s;"
                                       f" see {log_dir}")
                linked = time.monotonic() - restarted
                client.spin_for(AFTER)
                rows.append(restart_row(k, np.array(state), linked))
                print(f"restart {k}: {rows[-1]}", flush=True)
        finally:
            client.close()
    resumed = np.array([row["tracking_ms"] for row in rows])
    summary = {"restarts": len(rows), "within_200ms": int(np.sum(resumed <= 1e3 * TARGET)),
               "tracking_p50_ms": float(np.median(resumed)),
               "tracking_max_ms": float(resumed.max()),
               "linked_p50_s": float(np.median([row["linked_s"] for row in rows])),
               "load_average": os.getloadavg()[0]}
    print(f"\nsummary: {summary}")
    return finish("restart", rows, args.json, summary=summary, logs=str(log_dir),
                  targets={"tracking_ms": f"<= {1e3 * TARGET:g} in every restart"})


def restart_row(k: int, state: np.ndarray, linked: float) -> dict[str, Any]:
    """One restart's figures from its controller_state rows (stamp [s], reference, error)."""
    stamps, reference, error = state.T
    first = int(np.argmax(np.abs(reference - HOLD) < 1e-12))
    tracking = np.flatnonzero(np.abs(error[first:]) < BAND * HOLD)
    resumed = plant_time(stamps[first:first + tracking[0] + 1]) if tracking.size else np.inf
    held = tracking.size and bool(np.all(np.abs(error[first + tracking[0] + 100:]) < BAND * HOLD))
    return {"restart": k, "linked_s": linked, "held_samples": first, "tracking_ms": 1e3 * resumed,
            "stays_within": held, "skipped_ticks": int(np.sum(
                np.where(np.diff(stamps) > MAX_LAG * PERIOD, np.diff(stamps) / PERIOD, 0.0))),
            "load_average": os.getloadavg()[0]}
