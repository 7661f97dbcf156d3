"""Real-time settings: SCHED_FIFO for the loop's nodes (PIEZO_REALTIME=1), idle CPUs kept polling
(PIEZO_IDLE_POLL), plant and controller on one CPU (PIEZO_LOOP_CPU), timer slack."""


from __future__ import annotations

import os
import struct
import sys
from collections.abc import Callable
from types import MappingProxyType

from rclpy.node import Node

# SCHED_FIFO priority by executable on the loop's critical path (sample -> command -> step);
# the plant's deadline comes first. docs/performance.md has what each choice measured.
REALTIME_PRIORITY = MappingProxyType(
    {"plant": 50, "controller": 49, "reference_generator": 40, "loop": 50})
# The nodes whose wake-ups make the sample -> command -> step path keep the CPUs awake.
WAKEFUL_NODES = ("plant", "controller", "excitation", "loop")
CPU_LATENCY_REQUEST = "/dev/cpu_dma_latency"  # PM QoS, include/linux/pm_qos.h
# The processes of the sample -> command -> step path that PIEZO_LOOP_CPU puts on one CPU.
PATH_NODES = ("plant", "controller", "excitation")


def reduce_timer_slack() -> None:
    """Linux wakes a sleeping process up to 50 us late by default (timer slack); 1 ns here, so
    the executor's waits end when asked. Elsewhere nothing changes."""
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_timerslack = 29
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_timerslack, 1, 0, 0, 0)


def set_realtime_priority(executable: str) -> int | None:
    """SCHED_FIFO at REALTIME_PRIORITY[executable] for this thread and the threads it starts
    later: call before rclpy.init, so DDS's receive threads, which hand each sample and command
    to the executor, inherit it. (Not SCHED_RESET_ON_FORK: it resets new threads too.)

    Parameters
    ----------
    executable : str
        The process's executable.

    Returns
    -------
    int or None
        The priority set; None if none applies (PIEZO_REALTIME unset, an executable off the
        path) or it is refused (said on stderr).
    """
    priority = REALTIME_PRIORITY.get(executable)
    if priority is None or os.environ.get("PIEZO_REALTIME", "0") != "1" \
            or not hasattr(os, "SCHED_FIFO"):
        return None
    try:
        os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(priority))
    except OSError as error:  # EPERM: not root and no rtprio limit
        print(f"{executable}: normal scheduling, SCHED_FIFO refused ({error.strerror}); the"
              " loop is then open to delays by any other process", file=sys.stderr)
        return None
    return priority


def hold_cpus_awake(executable: str) -> tuple[int | None, str]:
    """For the WAKEFUL_NODES on the wall clock, unless PIEZO_IDLE_POLL=0: a PM QoS request of
    0 us CPU wake-up latency, held while the returned descriptor is open (the kernel drops it
    when the process ends, however it ends), and what the node should log of it ("": nothing).
    An idle CPU then polls in the kernel's idle loop instead of halting: a halted CPU, above all
    a virtual one, takes tens of microseconds to wake for the next sample or command. The poll
    is what a CPU does when no thread wants it, so it takes no time from any process; its cost
    is power, and a hypervisor sees the vCPUs busy. Writing the request needs root or a udev
    rule (docs/performance.md).

    Parameters
    ----------
    executable : str
        The process's executable.

    Returns
    -------
    tuple of (int or None, str)
        The request's file descriptor (None: no request held) and the line to log.
    """
    if (executable not in WAKEFUL_NODES or os.environ.get("PIEZO_IDLE_POLL", "1") == "0"
            or not sys.platform.startswith("linux")):
        return None, ""
    try:
        request = os.open(CPU_LATENCY_REQUEST, os.O_WRONLY)
    except OSError as error:
        return None, (f"idle CPUs may halt between samples, each wake-up then costs tens of us:"
                      f" {CPU_LATENCY_REQUEST} refused ({error.strerror}; docs/performance.md)")
    os.write(request, struct.pack("i", 0))
    return request, ("idle CPUs poll instead of halting while this node runs"
                     f" ({CPU_LATENCY_REQUEST} 0 us; PIEZO_IDLE_POLL=0 lets them halt)")


def share_loop_cpu(executable: str) -> str:
    """For the PATH_NODES on the wall clock, with PIEZO_LOOP_CPU set: every thread of this
    process, and each it starts later, on one CPU: ``auto`` the last this process may use, or
    the one named; unset, empty or ``off``: any. Returns what the node should log ("": nothing).

    Plant and controller take turns (the plant waits for the command), so one CPU serves both.
    On a virtual machine whose host stops a vCPU for milliseconds, a controller woken onto the
    stopped vCPU misses every sample until it runs again, while the plant steps on; on one CPU
    the host stops both, and the plant catches up. A wake-up between them is then local too, no
    interrupt to another CPU (docs/performance.md).

    Parameters
    ----------
    executable : str
        The process's executable.

    Returns
    -------
    str
        The line to log ("" if nothing was set).

    Raises
    ------
    ValueError
        PIEZO_LOOP_CPU names a CPU this process may not use, or is not a CPU.
    """
    setting = os.environ.get("PIEZO_LOOP_CPU", "").strip().lower()
    if executable not in PATH_NODES or setting in ("", "off") \
            or not hasattr(os, "sched_setaffinity"):
        return ""
    allowed = os.sched_getaffinity(0)
    cpu = max(allowed) if setting == "auto" else int(setting) if setting.isdigit() else -1
    if cpu not in allowed:
        raise ValueError(f"PIEZO_LOOP_CPU must be auto, off or a CPU this process may use"
                         f" ({', '.join(map(str, sorted(allowed)))}), got {setting!r}")
    every_thread(lambda tid: os.sched_setaffinity(tid, {cpu}))
    return (f"this node's threads run on CPU {cpu} (PIEZO_LOOP_CPU={setting}), where plant and"
            " controller take turns")


def on_deadlines(node: Node) -> bool:
    """Whether the node runs on the wall clock: in lockstep (sim time) nothing is late, so a
    real-time priority would only take the CPU from everything else for the whole run.

    Parameters
    ----------
    node : Node
        The node, its parameters declared.

    Returns
    -------
    bool
        False under sim time or with a clock_mode other than realtime.
    """
    if node.get_parameter("use_sim_time").value:
        return False
    return not (node.has_parameter("clock_mode")
                and node.get_parameter("clock_mode").value != "realtime")


def at_realtime_priority() -> bool:
    """Whether this thread runs under SCHED_FIFO."""
    return hasattr(os, "SCHED_FIFO") and os.sched_getscheduler(0) == os.SCHED_FIFO


def release_realtime_priority() -> None:
    """Every thread of this process back to the normal policy."""
    every_thread(lambda tid: os.sched_setscheduler(tid, os.SCHED_OTHER, os.sched_param(0)))


def every_thread(apply: Callable[[int], object]) -> None:
    """``apply(tid)`` for each thread of this process; one that has ended meanwhile is passed.

    Parameters
    ----------
    apply : callable
        ``apply(tid)``; an OSError from it is taken for a thread that has ended.
    """
    for tid in os.listdir("/proc/self/task"):
        try:
            apply(int(tid))
        except OSError:  # the thread has ended
            pass
