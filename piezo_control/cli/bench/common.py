"""What the benchmarks share: the loop they time (the demo's adaptive loop), the machine the
figures come from, the table and JSON output, and timing helpers."""

from __future__ import annotations

import json
import os
import platform
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import contextmanager
from importlib.metadata import PackageNotFoundError, version
from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.analysis.simulation import Scenario
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

PERIOD = 1e-3  # [s]


def demo_scenario(duration: float) -> Scenario:
    """The demo's adaptive loop (config/px300_demo.yaml's gains) on a +/-50 um 1 Hz sine."""
    controller = {**config_parameters("px300_demo.yaml", "controller"), "mode": "adaptive"}
    return Scenario(PX300, controller, Waveform("sine", 50e-6, 0.0, 1.0), duration)


def package_realtime() -> bool:
    """Whether the nodes run as the package runs them (SCHED_FIFO, realtime.REALTIME_PRIORITY);
    PIEZO_REALTIME=0 in the environment measures them without."""
    return os.environ.get("PIEZO_REALTIME", "1") != "0"


def priority(fifo: bool) -> str:
    """How a case's nodes are scheduled, for its description."""
    return "SCHED_FIFO" if fifo else "normal priority"


def cpu_times() -> tuple[int, int]:
    """(steal, total) clock ticks of the whole machine since boot (/proc/stat)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return fields[7], sum(fields[:8])  # user nice system idle iowait irq softirq steal


def machine() -> dict[str, Any]:
    """What the figures came from."""
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text()
                  .splitlines() if line.startswith("model name")), platform.processor())
    try:
        rclpy_version = version("ros-jazzy-rclpy")
    except PackageNotFoundError:  # rclpy of a ROS install, not a wheel
        rclpy_version = "unknown"
    return {"nproc": os.cpu_count(), "cpu": model, "python": platform.python_version(),
            "rclpy": rclpy_version, "numpy": np.__version__,
            "load_average": os.getloadavg()}  # other work on the machine skews the figures


def print_table(title: str, rows: Sequence[dict[str, Any]]) -> None:
    """The rows as right-aligned columns under their keys (every row's, in order of first
    appearance; blank where a row has none), floats to 4 digits."""
    print(f"\n{title}")
    keys = list(dict.fromkeys(k for row in rows for k in row))
    cells = [[f"{row[k]:.4g}" if isinstance(row.get(k), float) else str(row.get(k, ""))
              for k in keys] for row in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    print("  ".join(k.rjust(w) for k, w in zip(keys, widths)))
    print("  ".join("-" * w for w in widths))
    for c in cells:
        print("  ".join(v.rjust(w) for v, w in zip(c, widths)))


def finish(name: str, rows: list[dict[str, Any]], path: Path | None, **extra: Any) -> int:
    """Print the rows as a table and write them, with the machine, to ``path`` (default
    bench_NAME.json)."""
    print_table(f"piezo bench {name}", rows)
    path = path or Path(f"bench_{name}.json")
    path.write_text(json.dumps({"benchmark": name, "machine": machine(), "rows": rows, **extra},
                               indent=2))
    print(f"\nwritten to {path}")
    return 0


Case = tuple[str, Callable[[], dict[str, Any]]]  # (description, measure one row)


def chosen(cases: Sequence[Case], wanted: Sequence[str] | None) -> list[Case]:
    """The cases whose description contains one of ``wanted`` (all without it); SystemExit
    naming every description when none does."""
    picked = [case for case in cases if not wanted or any(w in case[0] for w in wanted)]
    if not picked:
        raise SystemExit(f"piezo bench: no case matches --case {' / '.join(wanted or ())};"
                         f" the cases: {'; '.join(description for description, _ in cases)}")
    return picked


def timed(run: Callable[[], object], repeats: int = 1) -> tuple[float, float]:
    """Median (CPU seconds of the process, its threads included; wall seconds) of run()."""
    cpu, wall = [], []
    for _ in range(repeats):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - cpu0)
        wall.append(time.perf_counter() - wall0)
    return float(np.median(cpu)), float(np.median(wall))


def bench_domain() -> str:
    """The benchmark's ROS_DOMAIN_ID: the one set, else one of its own (another loop on the
    machine, a test or a demo, on the same domain would answer its plant too)."""
    return os.environ.get("ROS_DOMAIN_ID") or str(201 + os.getpid() % 30)


@contextmanager
def environment(**values: str) -> Iterator[None]:
    """The environment variables set to ``values`` for the block, then restored."""
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value
