"""Helpers of the tests over real DDS: node processes of one axis, JointState topic logs."""

from __future__ import annotations

import subprocess
from collections.abc import Sequence
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parent.parent
STARTUP_TIMEOUT = 30.0  # [s] process start, imports and DDS discovery on a loaded 2-core machine
RECORD_TIMEOUT = 30.0  # [s] of wall time for a span of stamps (TopicLog.span)


class TopicLog:
    """Every JointState of a topic as (stamp [s], {name: value}); names as in the message.
    Taken raw, as the nodes take them: bytes no JointState reads (a fault test's rogue ones)
    are skipped, where a typed subscription would stall this process's executor."""

    def __init__(self, client: object, topic: str) -> None:
        from sensor_msgs.msg import JointState

        self.names: list[str] = []
        self.rows: list[tuple[float, ...]] = []
        self.origin_ns: int | None = None  # stamps relative to the first: float keeps ns
        self.subscription = client.node.create_subscription(JointState, topic, self._receive,
                                                            1000, raw=True)

    def _receive(self, data: bytes) -> None:
        from piezo_control.bags import cdr

        try:
            stamp_ns, names, positions = cdr.parse_joint_state(data)
        except cdr.CdrError:
            return
        self.names = names
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        self.rows.append((1e-9 * (stamp_ns - self.origin_ns), *positions))

    def take(self) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Everything received since the last take: stamps [s] and one array per name."""
        rows, self.rows = self.rows, []
        data = np.array(rows, dtype=float).reshape(-1, 1 + len(self.names))
        return data[:, 0], {name: data[:, 1 + i] for i, name in enumerate(self.names)}

    def span(self, client: object, seconds: float) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """What comes from now over ``seconds`` of the messages' stamps, however much wall
        time the machine takes to give them (a topic that stopped fails after RECORD_TIMEOUT):
        as :meth:`take`."""
        self.take()

        def spanned() -> bool:
            return len(self.rows) > 1 and self.rows[-1][0] - self.rows[0][0] >= seconds

        assert client.spin_until(spanned, RECORD_TIMEOUT), f"no {seconds:g} s of samples came"
        return self.take()


def after_plant_stalls(stamps: np.ndarray, window: float = 0.1) -> np.ndarray:
    """Which samples come less than ``window`` s after the plant skipped ticks (a gap in its
    stamps of over DeadlineLoop.max_lag periods: it had no CPU). Its stage stood still while
    the reference moved on, so tracking errors there measure the machine, not the loop."""
    from piezo_control.ros.executor import MAX_LAG

    resumed = stamps[1:][np.diff(stamps) > MAX_LAG * 1e-3]
    return np.any((stamps[:, None] >= resumed) & (stamps[:, None] < resumed + window), axis=1)


# Bounds on a Fig. 9 case's RMS error as a share of its amplitude, per controller (0 V would
# give 0.71): about 2 x the worst offline case, `reproduce(dir, record_offline, ("tuned",),
# figures=("9",))`, whose shares are 0.45-1.9 % (adaptive) and 3.6-11.0 % (PI).
FIG9_RMS_SHARE = {"adaptive": 0.04, "pi": 0.22}


# The controller as plain PI over config/px300_demo.yaml (which starts the best controller):
# for tests that read PI's integrator or time PI's response.
PI_LOOP = ("-p", "mode:=pi", "-p", "feedforward:=none", "-p", "learning:=none")


def demo_params() -> dict[str, dict[str, object]]:
    """config/px300_demo.yaml's ros__parameters per node name (the '/**/' prefix dropped)."""
    import yaml

    text = yaml.safe_load((ROOT / "config" / "px300_demo.yaml").read_text())
    return {key.rsplit("/", 1)[-1]: value["ros__parameters"] for key, value in text.items()}


def start_axis(namespace: str, env: dict[str, str], log_dir: Path,
               extra: dict[str, Sequence[str]] | None = None) -> list[subprocess.Popen]:
    """plant, reference_generator and controller of one axis, with the demo parameter file."""
    from piezo_control.ros.processes import start_node

    processes = []
    for name in ("plant", "reference_generator", "controller"):
        ros_args = ["--params-file", str(ROOT / "config" / "px300_demo.yaml")]
        if namespace:
            ros_args += ["-r", f"__ns:={namespace}"]
        ros_args += list((extra or {}).get(name, ()))
        log = log_dir / f"{namespace.strip('/') or 'root'}_{name}.log"
        processes.append(start_node(name, ros_args, env, log))
    return processes


def stop_all(processes: Sequence[subprocess.Popen]) -> list[int]:
    from piezo_control.ros.processes import stop

    return [stop(process) for process in processes]


def wait_for_loop(client: object, log: TopicLog, processes: Sequence[subprocess.Popen],
                  log_dir: Path) -> None:
    """Until the closed loop runs (controller_state flows), or fail with the nodes' logs."""
    if client.spin_until(lambda: len(log.rows) > 200, STARTUP_TIMEOUT):
        return
    logs = "\n".join(f"--- {p.name}\n{p.read_text()}" for p in sorted(log_dir.glob("*.log")))
    exited = [p.args[4] for p in processes if p.poll() is not None]
    pytest.fail(f"loop not closed after {STARTUP_TIMEOUT} s; exited: {exited}\n{logs}")
