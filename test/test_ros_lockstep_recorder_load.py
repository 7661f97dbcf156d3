"""A lockstep record with every CPU kept busy by processes of the test's own: the recorder,
short of CPU, falls behind the plant, and still every sample is in the bag, stamps 0 .. N-1
periods without a gap, the record the same as on an idle machine (docs/safety.md, what lockstep
guarantees a recorder)."""

from __future__ import annotations

import os
import subprocess
import sys
from collections.abc import Iterator
from contextlib import contextmanager

import numpy as np
import pytest
from test_ros_excitation import (
    SAMPLES,
    check_identification_record,
    record_identification,
)

from piezo_control.bags.reader import load_run

BUSY_LIFETIME = 600.0  # [s] a busy process ends by itself after this, should the test die


@contextmanager
def busy_cpus(count: int) -> Iterator[None]:
    """``count`` processes spinning on the CPU for the block, killed after it."""
    spin = ("import time\n"
            f"end = time.monotonic() + {BUSY_LIFETIME}\n"
            "while time.monotonic() < end: pass")
    processes = [subprocess.Popen([sys.executable, "-c", spin], stdin=subprocess.DEVNULL)
                 for _ in range(count)]
    try:
        yield
    finally:
        for process in processes:
            process.kill()
            process.wait()


@pytest.mark.slow
def test_a_lockstep_recorder_short_of_cpu_gets_every_sample(ros_env, tmp_path):
    with busy_cpus(os.cpu_count() or 1):
        bag = record_identification(ros_env, tmp_path)
    stamps = load_run(bag)["displacement"]["stamp"]
    assert np.array_equal(stamps, np.arange(SAMPLES) * 1_000_000)  # k T, T = 1 ms, each once
    check_identification_record(bag)
    assert "every sample acknowledged" in (tmp_path / "2_plant.log").read_text()
