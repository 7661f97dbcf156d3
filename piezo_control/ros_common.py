"""What every node shares: parameters from ParamSpec tables, the executor, the deadline loop, main.

All nodes run ONE reused ``EventsExecutor`` driven by ``spin_once(timeout_sec=...)``: on this
build the default executor loses replies at 1 kHz and ``EventsExecutor.spin()`` runs no
callbacks and ignores SIGTERM, so the nodes own the loop and their own signal handling.
"""

from __future__ import annotations

import math
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Mapping, Sequence
from pathlib import Path
from typing import Any, TypeVar

import rclpy
from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.executors import Executor, SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.serialization import deserialize_message, serialize_message
from rclpy.signals import SignalHandlerOptions

from piezo_control import cdr
from piezo_control.parameters import ParamSpec, Value, validated

_INT64_MAX = 2**63 - 1
FINE_WINDOW = 2e-4  # [s] before a deadline: short waits only, so a late wake-up stays small
FINE_TIMEOUT = 5e-5  # [s] (polling with 0 s took the CPU the other nodes needed at start-up)
# Publisher history of the 1 kHz streams (stream_depth): the slack a slow subscriber (a
# recorder, a plotter) has before reliable delivery overwrites samples it has not acknowledged.
# Under sim time 1 s of samples: 100 lost recorder messages in lockstep runs on a machine loaded
# to 10 runnable processes. In real time 100 ms: Fast DDS walks a writer's whole history on each
# heartbeat's acknowledgement (every 3 s), and at 1000 that held a publish up to 1 ms each time
# (stale 0.29-0.47 % -> 0.06-0.10 %).
STREAM_DEPTH = 1000
REALTIME_STREAM_DEPTH = 100
LOCAL_UDP_PROFILE = Path(__file__).with_name("fastdds_localhost_udp.xml")
IDLE_TIMEOUT = 0.1  # [s] longest wait of an event-driven node (bounds the reaction to a signal)
# With PIEZO_REALTIME=1 in the environment, the SCHED_FIFO priority of the nodes on the loop's
# critical path (sample -> command -> step), by executable; the plant's deadline comes first.
# A FIFO thread runs until it blocks, so no normal process (a test, a build, a busy loop)
# delays its wake-up: on the loaded 2-core machine the stale share fell from 25-44 % to 0.6-2 %
# (docs/performance.md). Not the default: the rest of the machine then shares what the loop
# leaves (about one core), which on a machine shared by several loops and test runs starved
# the test processes. Where it is not permitted (not root, no rtprio limit) the node says so
# and runs normally; in lockstep it is given up (nothing is late there). The reference
# generator too, below them: over shared memory its writes locked the controller's port, which
# the plant's samples needed as well, and a preempted normal-priority writer held it for up to
# 0.3 s (stale 1.2-1.6 % -> 0.08-0.33 %, period deviation p99 0.74-0.77 -> 0.06-0.11 ms); over
# UDP (use_own_transport) its share is unmeasured.
REALTIME_PRIORITY = {"plant": 50, "controller": 49, "reference_generator": 40}
# The nodes that keep the CPUs awake with PIEZO_REALTIME=1 (start_idle_pollers): the two whose
# wake-ups make the sample -> command -> step path, which may run on two machines.
IDLE_POLL_NODES = ("plant", "controller")


def descriptor(spec: ParamSpec) -> ParameterDescriptor:
    """ROS descriptor of a ParamSpec: description with unit and range, numeric range, read-only."""
    desc = ParameterDescriptor(
        name=spec.name, description=spec.describe(), read_only=spec.read_only
    )
    if spec.low is None and spec.high is None:
        return desc
    if spec.kind is float:
        desc.floating_point_range = [FloatingPointRange(
            from_value=-math.inf if spec.low is None else float(spec.low),
            to_value=math.inf if spec.high is None else float(spec.high),
        )]
    elif spec.kind is int:
        desc.integer_range = [IntegerRange(
            from_value=-_INT64_MAX if spec.low is None else int(spec.low),
            to_value=_INT64_MAX if spec.high is None else int(spec.high),
        )]
    return desc


class ParameterBinding:
    """Declares a ParamSpec table on a node and applies changes atomically, or refuses them.

    ``apply(changes)`` receives the validated changes of one set request (all of an atomic set)
    and must either take all of them or raise ValueError having changed nothing; the request is
    then refused with that reason and the stored parameters stay as they were.
    """

    def __init__(
        self, node: Node, table: Mapping[str, ParamSpec],
        apply: Callable[[dict[str, Value]], None],
    ) -> None:
        self._table = table
        self._apply = apply
        for spec in table.values():
            node.declare_parameter(spec.name, spec.default, descriptor(spec))
        # Launch-time values (-p, --params-file) may set read-only parameters; still validated.
        self.values: dict[str, Value] = validated(
            table, {name: node.get_parameter(name).value for name in table}, allow_read_only=True
        )
        # Registered after declaring: rclpy also runs these callbacks for declarations.
        node.add_on_set_parameters_callback(self._on_set)

    def _on_set(self, parameters: Sequence[Parameter]) -> SetParametersResult:
        try:
            changes = validated(self._table, {p.name: p.value for p in parameters})
            self._apply(changes)
        except ValueError as error:
            return SetParametersResult(successful=False, reason=str(error))
        self.values.update(changes)
        return SetParametersResult(successful=True)


class StopFlag:
    """Set by SIGINT or SIGTERM, or by a shutdown of rclpy's context (looked at every
    CONTEXT_CHECK s: rclpy.ok() costs 1.6 us, and a lockstep period checks the flag about ten
    times); the loops check it between two waits."""

    CONTEXT_CHECK = 0.01  # [s]

    def __init__(self) -> None:
        self.stopped = False
        self._next_context_check = 0.0
        for signum in (signal.SIGINT, signal.SIGTERM):
            signal.signal(signum, self._handle)

    def _handle(self, signum: int, frame: Any) -> None:
        self.stopped = True

    def __bool__(self) -> bool:
        if not self.stopped and (now := time.monotonic()) >= self._next_context_check:
            self._next_context_check = now + self.CONTEXT_CHECK
            self.stopped = not rclpy.ok()
        return self.stopped


Parsed = TypeVar("Parsed")


def read_raw(data: bytes, parse: Callable[[bytes], Parsed], msg_type: type) -> Parsed:
    """A message taken raw, read by its piezo_control.cdr parser. One in another encapsulation
    than plain CDR (another DDS vendor's) is re-encoded by rclpy first. cdr.CdrError if neither
    reads it: the caller counts it as malformed."""
    try:
        return parse(data)
    except cdr.CdrError:
        try:
            plain = serialize_message(deserialize_message(data, msg_type))
        except Exception as error:  # rclpy raises what its C layer reports
            raise cdr.CdrError(f"no {msg_type.__name__}: {error}") from None
        return parse(plain)


class DeadlineLoop:
    """Calls ``tick(k, stamp_ns)`` at t_k = t0 + k / rate on the monotonic clock, spinning
    between.

    Deadlines are absolute, so the rate does not drift with the work done per tick.
    ``stamp_ns`` is the node clock's time at the deadline in ns (not at the late wake-up), i.e.
    the sampling instant.
    If the loop falls more than ``max_lag`` periods behind (a stall, a suspended process) it
    skips the missed ticks instead of bursting through them; ``skipped`` counts them.
    ``precise=False`` drops the short waits before each deadline: less CPU, wake-ups up to the
    scheduler's latency late (enough for a node whose output carries its own time).
    """

    def __init__(
        self, node: Node, rate: float, tick: Callable[[int, int], None], max_lag: int = 10,
        precise: bool = True,
    ) -> None:
        self.node = node
        self.period = 1.0 / rate
        self.tick = tick
        self.max_lag = max_lag
        self.fine_window = FINE_WINDOW if precise else 0.0
        self.skipped = 0

    def run(self, executor: Executor, stop: StopFlag) -> None:
        clock_origin_ns = self.node.get_clock().now().nanoseconds
        t0 = time.monotonic()
        k = 0
        while not stop:
            deadline = t0 + k * self.period
            remaining = deadline - time.monotonic()
            while remaining > 0.0 and not stop:
                fine = remaining <= self.fine_window
                wait = FINE_TIMEOUT if fine else remaining - self.fine_window
                executor.spin_once(timeout_sec=min(wait, remaining))
                remaining = deadline - time.monotonic()
            if stop:
                return
            if -remaining > self.max_lag * self.period:
                behind = int(-remaining / self.period)
                self.skipped += behind
                k += behind
                deadline = t0 + k * self.period
            self.tick(k, clock_origin_ns + round((deadline - t0) * 1e9))
            k += 1


class PiezoNode(Node):
    """A node that owns its loop: its DeadlineLoop if it set one, else it serves callbacks."""

    loop: DeadlineLoop | None = None

    def run(self, executor: Executor, stop: StopFlag) -> None:
        if self.loop is not None:
            self.loop.run(executor, stop)
            return
        while not stop:
            executor.spin_once(timeout_sec=IDLE_TIMEOUT)


def reduce_timer_slack() -> None:
    """Linux wakes a sleeping process up to 50 us late by default (timer slack); 1 ns here, so
    the executor's waits end when asked. Elsewhere nothing changes."""
    if sys.platform.startswith("linux"):
        import ctypes

        pr_set_timerslack = 29
        ctypes.CDLL(None, use_errno=True).prctl(pr_set_timerslack, 1, 0, 0, 0)


def use_own_transport() -> None:
    """Fast DDS between processes over UDP, not shared memory, unless the environment already
    configures Fast DDS (FASTRTPS_DEFAULT_PROFILES_FILE, FASTDDS_BUILTIN_TRANSPORTS). Call
    before rclpy.init.

    Each shared-memory port holds a lock that every writer to it takes, from any process, and a
    process that opens a port runs a health check that sleeps a third of the port's
    healthy_check_timeout_ms (its creator's: 333 ms by default) while the port's listener looks
    idle. A tool joining the graph (its client, its first reply) so stopped displacement at the
    controller for 0.33 s (a controller thread in that sleep, strace). Over UDP no other process
    holds anything the loop waits on, at the same latency (docs/safety.md).

    With ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST rmw_fastrtps adds the shared-memory transport
    itself, so FASTDDS_BUILTIN_TRANSPORTS has no effect there: the node takes LOCAL_UDP_PROFILE
    (the same localhost discovery, over UDP) and leaves the range to the profile. With static
    peers rmw's own localhost set-up stays (it is what reaches them). Another rmw is left as
    it is: the profile's SYSTEM_DEFAULT range would be its own default, the subnet."""
    if ("FASTRTPS_DEFAULT_PROFILES_FILE" in os.environ or "FASTDDS_BUILTIN_TRANSPORTS" in os.environ
            or not os.environ.get("RMW_IMPLEMENTATION", "rmw_fastrtps").startswith("rmw_fastrtps")):
        return
    localhost = (os.environ.get("ROS_LOCALHOST_ONLY") == "1"
                 or os.environ.get("ROS_AUTOMATIC_DISCOVERY_RANGE") == "LOCALHOST")
    if not localhost:
        os.environ["FASTDDS_BUILTIN_TRANSPORTS"] = "UDPv4"
    elif not os.environ.get("ROS_STATIC_PEERS"):
        os.environ["FASTRTPS_DEFAULT_PROFILES_FILE"] = str(LOCAL_UDP_PROFILE)
        os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "SYSTEM_DEFAULT"
        os.environ.pop("ROS_LOCALHOST_ONLY", None)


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
    """With PIEZO_REALTIME=1 (and PIEZO_IDLE_POLL not 0), for the IDLE_POLL_NODES: one
    SCHED_IDLE busy loop per CPU, as the kernel's idle=poll or a 0 in /dev/cpu_dma_latency would
    do where the machine allows it (this VM has neither). A halted CPU, above all a virtual one,
    takes tens of microseconds to wake for the next sample or command; one kept busy takes the
    woken thread at once (here: stale 1.1 -> 0.5 %, latency p99 0.83 -> 0.55 ms, period
    deviation p99 0.17 -> 0.03 ms). They take no time from any other process, but keep every
    CPU at 100 % while the node runs. Started before the node takes SCHED_FIFO and before
    rclpy.init, so they inherit neither the priority nor DDS's threads."""
    if (executable not in IDLE_POLL_NODES or os.environ.get("PIEZO_REALTIME", "0") != "1"
            or os.environ.get("PIEZO_IDLE_POLL", "1") == "0" or not hasattr(os, "SCHED_IDLE")):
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


def stream_depth(node: Node) -> int:
    """The history of the node's 1 kHz publishers (see STREAM_DEPTH)."""
    return REALTIME_STREAM_DEPTH if on_deadlines(node) else STREAM_DEPTH


def release_realtime_priority() -> None:
    """Every thread of this process back to the normal policy."""
    for tid in os.listdir("/proc/self/task"):
        try:
            os.sched_setscheduler(int(tid), os.SCHED_OTHER, os.sched_param(0))
        except OSError:  # the thread has ended
            pass


def main(node_classes: Sequence[Callable[[], PiezoNode]], args: list[str] | None = None,
         executable: str | None = None) -> int:
    """Init, run the nodes on one EventsExecutor until SIGINT/SIGTERM, shut down cleanly. The
    first node's ``run`` drives the executor; several share a process only on sim time (in real
    time each keeps its own loop and priority). ``executable``: for the real-time settings, by
    default the first node's module (the node modules are piezo_control.nodes.<executable>)."""
    reduce_timer_slack()
    use_own_transport()
    executable = executable or node_classes[0].__module__.rsplit(".", 1)[-1]
    pollers = start_idle_pollers(executable)
    realtime = set_realtime_priority(executable) is not None
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    # PIEZO_EXECUTOR=single: the default executor, only as `piezo bench`'s naive baseline.
    single = os.environ.get("PIEZO_EXECUTOR") == "single"
    executor = SingleThreadedExecutor() if single else EventsExecutor()
    nodes: list[PiezoNode] = []
    try:
        for node_class in node_classes:
            nodes.append(node_class())
        on_time = [node.get_name() for node in nodes if on_deadlines(node)]
        if len(nodes) > 1 and on_time:
            raise ValueError(f"{', '.join(on_time)} would run on the wall clock: nodes share a"
                             " process only in lockstep (the plant's clock_mode lockstep,"
                             " use_sim_time true for the others)")
        if not on_time:  # lockstep: nothing is late, every CPU is busy anyway
            stop_idle_pollers(pollers)
            if realtime:
                release_realtime_priority()
        for node in nodes:
            executor.add_node(node)
        nodes[0].run(executor, stop)
    except ValueError as error:  # a bad launch-time parameter: say which and exit non-zero
        print(f"error: {error}", file=sys.stderr)
        return 2
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        stop_idle_pollers(pollers)
    return 0
