"""PIEZO_REALTIME=1: SCHED_FIFO for the loop's nodes and SCHED_IDLE pollers; timer slack."""


from __future__ import annotations

import os
import subprocess
import sys

from rclpy.node import Node

# SCHED_FIFO priority by executable on the loop's critical path (sample -> command -> step);
# the plant's deadline comes first. docs/performance.md has what each choice measured.
REALTIME_PRIORITY = {"plant": 50, "controller": 49, "reference_generator": 40, "loop": 50}
# The nodes whose wake-ups make the sample -> command -> step path keep the CPUs awake.
IDLE_POLL_NODES = ("plant", "controller")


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
    to the executor, inherit it. Returns the priority set, None if none applies or it is
    refused. (Not SCHED_RESET_ON_FORK: it resets new threads too.)"""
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


# A poller: SCHED_IDLE, so it runs only on a CPU that would otherwise halt, and killed with the
# node (PR_SET_PDEATHSIG; if the node died before that took effect, it ends at once).
_IDLE_POLLER = """
import ctypes, os, signal, sys
os.sched_setscheduler(0, os.SCHED_IDLE, os.sched_param(0))
signal.signal(signal.SIGINT, signal.SIG_IGN)
ctypes.CDLL(None).prctl(1, signal.SIGKILL)
if os.getppid() != int(sys.argv[1]):
    raise SystemExit
while True:
    pass
"""


def start_idle_pollers(executable: str) -> list[subprocess.Popen[bytes]]:
    """With PIEZO_REALTIME=1 and PIEZO_IDLE_POLL=1, for the IDLE_POLL_NODES: one SCHED_IDLE
    busy loop per CPU, the user-space form of the kernel's idle=poll (or a 0 in
    /dev/cpu_dma_latency) for machines that offer neither. A halted CPU, above all a virtual
    one, takes tens of microseconds to wake for the next sample or command; a busy one takes the
    woken thread at once. Not by default: they keep every CPU at 100 % while the node runs, and
    a subscriber at normal priority beside them was measured losing samples
    (docs/performance.md). Started before the node takes SCHED_FIFO and before rclpy.init, so
    they inherit neither the priority nor DDS's threads."""
    if (executable not in IDLE_POLL_NODES or os.environ.get("PIEZO_REALTIME", "0") != "1"
            or os.environ.get("PIEZO_IDLE_POLL", "0") != "1" or not hasattr(os, "SCHED_IDLE")):
        return []
    return [subprocess.Popen([sys.executable, "-S", "-c", _IDLE_POLLER, str(os.getpid())],
                             stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL,
                             stderr=subprocess.DEVNULL)
            for _ in range(os.cpu_count() or 1)]


def stop_idle_pollers(pollers: list[subprocess.Popen[bytes]]) -> None:
    for poller in pollers:
        poller.kill()
    for poller in pollers:
        poller.wait()
    pollers.clear()


def on_deadlines(node: Node) -> bool:
    """Whether the node runs on the wall clock: in lockstep (sim time) nothing is late, so a
    real-time priority would only take the CPU from everything else for the whole run."""
    if node.get_parameter("use_sim_time").value:
        return False
    return not (node.has_parameter("clock_mode")
                and node.get_parameter("clock_mode").value != "realtime")


def at_realtime_priority() -> bool:
    """Whether this thread runs under SCHED_FIFO."""
    return hasattr(os, "SCHED_FIFO") and os.sched_getscheduler(0) == os.SCHED_FIFO


def release_realtime_priority() -> None:
    """Every thread of this process back to the normal policy."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setscheduler(int(tid), os.SCHED_OTHER, os.sched_param(0))
        except OSError:  # the thread has ended
            pass
