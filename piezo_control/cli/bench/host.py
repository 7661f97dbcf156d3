"""`piezo bench host`: what this machine gives a 1 kHz loop before any node runs, in the manner of
cyclictest: how late a sleeping thread wakes and what each wake-up costs, how often a 1 kHz
deadline loop of sleeps stalls, how often the host takes a running CPU (a busy loop's gaps),
and an idle EventsExecutor turn; the wake-ups also with idle CPUs polling, as the loop's nodes
keep them. The loop figures of `piezo bench loop` cannot be better than these; on a virtual
machine they say how much of a stale sample is the host's."""

from __future__ import annotations

import argparse
import os
import time
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import Any

import numpy as np

from piezo_control.cli.bench.common import PERIOD, cpu_times, finish
from piezo_control.ros.realtime import hold_cpus_awake, reduce_timer_slack

STALL = 2.5e-3  # [s] a period this long is a stall: the loop's grace and a sample are gone
WAKE_UPS = 2000  # sleeps of one period in the wake-up rows


@contextmanager
def steal_share() -> Iterator[dict[str, float]]:
    """The share of the CPUs' time the host gave to others during the block, %."""
    figures: dict[str, float] = {}
    steal0, total0 = cpu_times()
    yield figures
    steal1, total1 = cpu_times()
    figures["steal_pct"] = 100.0 * (steal1 - steal0) / max(total1 - total0, 1)


def wake_ups(sleep: Callable[[float], object]) -> dict[str, Any]:
    """WAKE_UPS calls of ``sleep(PERIOD)``: how late each returned, and the process's CPU per
    call (the kernel's part of a sleep and a wake-up included)."""
    late = np.empty(WAKE_UPS)
    cpu0 = time.process_time()
    for i in range(WAKE_UPS):
        start = time.perf_counter()
        sleep(PERIOD)
        late[i] = time.perf_counter() - start - PERIOD
    cpu = (time.process_time() - cpu0) / WAKE_UPS
    return {"late_p50_us": float(np.median(late)) * 1e6,
            "late_p99_us": float(np.percentile(late, 99)) * 1e6,
            "late_max_us": float(late.max()) * 1e6, "cpu_per_wake_up_us": cpu * 1e6}


def stalls(ticks: np.ndarray, duration: float) -> dict[str, Any]:
    """Figures of a loop's tick instants [s]: periods of STALL or more (per minute), the longest,
    and the 99th percentile of a period's deviation from PERIOD."""
    periods = np.diff(ticks)
    return {"stalls_per_min": float(np.count_nonzero(periods >= STALL)) * 60.0 / duration,
            "longest_ms": float(periods.max()) * 1e3 if periods.size else 0.0,
            "period_dev_p99_ms": float(np.percentile(np.abs(periods - PERIOD), 99)) * 1e3
            if periods.size else 0.0}


def deadline_loop(duration: float) -> np.ndarray:
    """A 1 kHz loop sleeping to absolute deadlines, as a node's DeadlineLoop does: its ticks."""
    count = int(duration / PERIOD)
    ticks = np.empty(count)
    t0 = time.monotonic()
    for k in range(count):
        remaining = t0 + k * PERIOD - time.monotonic()
        if remaining > 0.0:
            time.sleep(remaining)
        ticks[k] = time.monotonic()
    return ticks


def busy_gaps(duration: float) -> dict[str, Any]:
    """A loop that never sleeps for ``duration`` s: the gaps of STALL or more (per minute)
    where the host (or another process) took its CPU, and the longest gap."""
    gaps, longest = 0, 0.0
    last = time.monotonic()
    end = last + duration
    while (now := time.monotonic()) < end:
        gap = now - last
        gaps += gap >= STALL
        longest = max(longest, gap)
        last = now
    return {"stalls_per_min": gaps * 60.0 / duration, "longest_ms": longest * 1e3}


@contextmanager
def idle_executor() -> Iterator[Callable[[float], object]]:
    """spin_once(timeout) of an EventsExecutor with one node and nothing to do, on a context of
    its own (shut down after)."""
    import rclpy
    from rclpy.context import Context
    from rclpy.experimental import EventsExecutor

    context = Context()
    rclpy.init(context=context)
    try:
        executor = EventsExecutor(context=context)
        executor.add_node(rclpy.create_node("piezo_bench_host", context=context))
        yield lambda timeout: executor.spin_once(timeout_sec=timeout)
        executor.shutdown()
    finally:
        rclpy.try_shutdown(context=context)


def idle_executor_wake_ups() -> dict[str, Any]:
    with idle_executor() as turn:
        return wake_ups(turn)


def with_cpus_polling(measure: Callable[[], dict[str, Any]]) -> Callable[[], dict[str, Any]]:
    """``measure`` with idle CPUs polling, as the loop's nodes keep them (realtime.hold_cpus_awake);
    where that is refused, the refusal instead."""
    def measured() -> dict[str, Any]:
        request, notice = hold_cpus_awake("plant")
        if request is None:
            return {"note": notice}
        try:
            return measure()
        finally:
            os.close(request)
    return measured


def row(description: str, measure: Callable[[], dict[str, Any]]) -> dict[str, Any]:
    print(f"host: {description} ...", flush=True)
    with steal_share() as steal:
        figures = measure()
    return {"case": description, **figures, **steal}


def run(args: argparse.Namespace) -> int:
    duration = args.duration
    rows = [row("sleep 1 ms, the default timer slack", lambda: wake_ups(time.sleep))]
    reduce_timer_slack()  # as every node does: the rows below are what the nodes get
    rows += [
        row("sleep 1 ms, timer slack 1 ns", lambda: wake_ups(time.sleep)),
        row("sleep 1 ms, timer slack 1 ns, idle CPUs polling",
            with_cpus_polling(lambda: wake_ups(time.sleep))),
        row("EventsExecutor.spin_once 1 ms, nothing to do", idle_executor_wake_ups),
        row("EventsExecutor.spin_once 1 ms, nothing to do, idle CPUs polling",
            with_cpus_polling(idle_executor_wake_ups)),
        row(f"1 kHz loop on deadlines, {duration:g} s",
            lambda: stalls(deadline_loop(duration), duration)),
        row(f"busy loop, {duration / 2:g} s", lambda: busy_gaps(duration / 2)),
    ]
    return finish("host", rows, args.json, stall_ms=STALL * 1e3)
