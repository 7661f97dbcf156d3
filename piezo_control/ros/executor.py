"""Every node's executor, loop and main.

All nodes run ONE reused ``EventsExecutor`` driven by ``spin_once(timeout_sec=...)``: in
Jazzy's rclpy (7.1) the default executor loses replies at 1 kHz and ``EventsExecutor.spin()``
runs no callbacks and ignores SIGTERM, so the nodes own the loop and their own signal handling.
"""


from __future__ import annotations

import logging
import os
import signal
import sys
import time
from collections.abc import Callable, Sequence
from contextlib import AbstractContextManager, nullcontext
from typing import Any

import rclpy
from rclpy.exceptions import ParameterException
from rclpy.executors import SingleThreadedExecutor
from rclpy.experimental import EventsExecutor
from rclpy.impl.logging_severity import LoggingSeverity
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from piezo_control.params.files import check_params_file, params_files
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.parameter_requests import ParameterRequests, ServingExecutor
from piezo_control.ros.rclpy_adapter import log_line
from piezo_control.ros.realtime import (
    at_realtime_priority,
    hold_cpus_awake,
    on_deadlines,
    reduce_timer_slack,
    release_realtime_priority,
    set_realtime_priority,
    share_loop_cpu,
)
from piezo_control.ros.transport import use_own_transport

FINE_WINDOW = 2e-4  # [s] before a deadline: short waits only, so a late wake-up stays small
FINE_TIMEOUT = 5e-5  # [s] a short wait (0 s would poll and take the other nodes' CPU)
IDLE_TIMEOUT = 0.1  # [s] longest wait of an event-driven node (bounds the reaction to a signal)
# [periods] a DeadlineLoop further behind skips the ticks it missed (a suspended process); less
# (a host's stall of some ms) it catches up tick by tick, so a plant's stage loses no time
MAX_LAG = 50


class StopFlag:
    """Set by SIGINT or SIGTERM, or by a shutdown of rclpy's context; the loops check it
    between two waits (``bool(stop)``). The context is looked at every CONTEXT_CHECK s only:
    rclpy.ok() costs more than a flag, and a lockstep period checks it about ten times.

    It installs the process's SIGINT and SIGTERM handlers: signals are the process's, so
    :func:`main` makes one, and the process ends with it.
    """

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


class DeadlineLoop:
    """Calls ``tick(k, stamp_ns)`` at t_k = t0 + k / rate on the monotonic clock, spinning
    between, and answers the parameter requests due after each tick.

    Deadlines are absolute, so the rate does not drift with the work done per tick.
    If the loop falls more than ``max_lag`` periods behind (a suspended process) it skips the
    missed ticks instead of bursting through them; ``skipped`` counts them.
    At a deadline where ``ready()`` is false the loop serves callbacks until it is true, for up
    to ``grace`` seconds past the deadline, or past its wake-up if it woke later, then ticks
    (the stamp stays the deadline's). More than a period behind, while each tick had its input,
    it waits up to a period: the producer, held off with it, answers from a backlog.
    A thread at SCHED_FIFO (PIEZO_REALTIME=1) sleeps through the last FINE_WINDOW instead
    (clock_nanosleep, woken on time at its priority): short waits in a row would poll, taking a
    CPU from every normal process; a callback that comes meanwhile is served after the tick.

    Parameters
    ----------
    node : Node
        The node whose clock stamps the ticks.
    rate : float
        [Hz] the tick rate.
    tick : callable
        ``tick(k, stamp_ns)``; ``stamp_ns`` [ns] is the node clock's time at the deadline (not
        at the late wake-up), i.e. the sampling instant.
    max_lag : int, optional
        [periods] how far behind the loop catches up tick by tick.
    precise : bool, optional
        False drops the short waits before each deadline: less CPU, wake-ups up to the
        scheduler's latency late (enough for a node whose output carries its own time).
    ready : callable, optional
        ``ready()``: whether the next tick's input is in; None: never waited for.
    grace : float, optional
        [s] how long a tick waits for ``ready()``.
    """

    def __init__(
        self, node: Node, rate: float, tick: Callable[[int, int], None], max_lag: int = MAX_LAG,
        precise: bool = True, ready: Callable[[], bool] | None = None, grace: float = 0.0,
    ) -> None:
        self.node = node
        self.period = 1.0 / rate
        self.tick = tick
        self.max_lag = max_lag
        self.fine_window = FINE_WINDOW if precise else 0.0
        self.skipped = 0
        self.ready = ready
        self.grace = grace

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Tick until ``stop``.

        Parameters
        ----------
        executor : ServingExecutor
            Spun between the ticks; it answers the parameter requests after each.
        stop : StopFlag
            Checked between two waits.
        """
        clock_origin_ns = self.node.get_clock().now().nanoseconds
        sleep_fine = at_realtime_priority()
        t0 = time.monotonic()
        k = 0
        answered = True  # whether the last tick had its input
        while not stop:
            deadline = t0 + k * self.period
            remaining = deadline - time.monotonic()
            while remaining > 0.0 and not stop:
                fine = remaining <= self.fine_window
                if fine and sleep_fine:
                    time.sleep(remaining)
                else:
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
            elif self.ready is not None:
                # from the later of the deadline and the wake-up: woken late, the plant first
                # takes what came meanwhile, and in catching up waits for each answer
                now = time.monotonic()
                catching_up = now - deadline > self.period
                wait = (self.period if self.grace > 0.0 and answered and catching_up
                        else self.grace)
                answered = self._wait_for_ready(executor, max(deadline, now) + wait)
            self.tick(k, clock_origin_ns + round((deadline - t0) * 1e9))
            executor.between_samples()
            k += 1


    def _wait_for_ready(self, executor: ServingExecutor, until: float) -> bool:
        """Serve callbacks until ``ready()`` or the monotonic time ``until``; whether ready."""
        while not (ready := self.ready()) and (left := until - time.monotonic()) > 0.0:
            executor.spin_once(timeout_sec=left)
        return ready


class PiezoNode(Node):
    """A node that owns its loop: its DeadlineLoop if it set one, else it serves callbacks.

    Its parameter services are answered between samples by the ServingExecutor it is added to
    (:mod:`.parameter_requests`), its per-sample topics made by its hub
    (:mod:`.intra_process`).

    Parameters
    ----------
    name : str
        The node's name.
    hub : Hub, optional
        The composition's hub; None: a hub of its own that composes nothing (every topic over
        DDS).
    **options
        rclpy Node's other arguments (``parameter_overrides``, ...).
    """

    loop: DeadlineLoop | None = None
    serving: ServingExecutor | None = None  # the executor answering its parameter requests

    def __init__(self, name: str, hub: Hub | None = None, **options: Any) -> None:
        super().__init__(name, start_parameter_services=False, **options)
        self.hub = hub if hub is not None else Hub()
        self.parameter_requests = ParameterRequests(self)

    def destroy_node(self) -> None:
        """Destroy the node and its parameter services, no longer answered by its executor."""
        if self.serving is not None:
            self.serving.stop_serving(self)
        self.parameter_requests.destroy()
        super().destroy_node()

    def log_event(self, level: int, message: str) -> None:
        """A runtime's event (safety.Log) in the node's log.

        Parameters
        ----------
        level : int
            A logging level: WARNING and above are warnings, the rest info.
        message : str
            The event.
        """
        # log_line, not the logger's own methods: they look for their caller in the source
        # files, a millisecond per line, and each accepted parameter set is a line
        log_line(self.get_logger(), LoggingSeverity.WARN if level >= logging.WARNING
                 else LoggingSeverity.INFO, message)

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Run the node's loop, or serve callbacks, until ``stop``.

        Parameters
        ----------
        executor : ServingExecutor
            The executor of the process's nodes.
        stop : StopFlag
            Checked between two waits.
        """
        if self.loop is not None:
            self.loop.run(executor, stop)
            return
        while not stop:
            executor.spin_once(timeout_sec=IDLE_TIMEOUT)


def main(node_classes: Sequence[Callable[[], PiezoNode]], args: list[str] | None = None,
         executable: str | None = None,
         compose: Callable[[list[PiezoNode]], AbstractContextManager[object]] | None = None,
         ) -> int:
    """Init, run the nodes on one EventsExecutor until SIGINT/SIGTERM, shut down cleanly.

    The first node's ``run`` drives the executor; several share a process only on sim time (in
    real time each keeps its own loop and priority), unless ``compose`` joins them.

    What this sets is the process's, for as long as it runs, so a process runs one ``main``:
    rclpy's default context, the signal handlers (:class:`StopFlag`), the Fast DDS transport's
    environment, the timer slack, SCHED_FIFO (released in lockstep), the CPU affinity and the
    request that keeps idle CPUs polling (:mod:`.realtime`, closed at the end). The package's
    own state is the nodes', the executor's and the composition's.

    Parameters
    ----------
    node_classes : sequence of callable
        Each makes a node (a class, or a class given its hub).
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.
    executable : str, optional
        The executable, for the real-time settings; None: the first node's module
        (piezo_control.ros.nodes.<executable>).
    compose : callable, optional
        ``compose(nodes)``: given the nodes once made, it may add nodes to the list, and its
        context spans the run (nodes/loop.py).

    Returns
    -------
    int
        The exit status: 0, or 2 after a bad launch value or parameter file (one line on
        stderr).
    """
    try:  # a missing or malformed --params-file: one line, not rcl's traceback
        for path in params_files(sys.argv if args is None else args):
            check_params_file(path)
    except ValueError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    reduce_timer_slack()
    use_own_transport()
    executable = executable or node_classes[0].__module__.rsplit(".", 1)[-1]
    realtime = set_realtime_priority(executable) is not None
    rclpy.init(args=args, signal_handler_options=SignalHandlerOptions.NO)
    stop = StopFlag()
    # PIEZO_EXECUTOR=single: the default executor, only as `piezo bench`'s naive baseline.
    single = os.environ.get("PIEZO_EXECUTOR") == "single"
    executor = ServingExecutor(SingleThreadedExecutor() if single else EventsExecutor())
    nodes: list[PiezoNode] = []
    awake: int | None = None  # the request that keeps idle CPUs polling (realtime.py)
    starting = True  # until the loop runs: a ValueError is a bad launch value or combination
    try:
        for node_class in node_classes:
            nodes.append(node_class())
        on_time = [node.get_name() for node in nodes if on_deadlines(node)]
        if len(nodes) > 1 and on_time and compose is None:
            raise ValueError(f"{', '.join(on_time)} would run on the wall clock: nodes share a"
                             " process only in lockstep (the plant's clock_mode lockstep,"
                             " use_sim_time true for the others)")
        if not on_time:  # lockstep: nothing is late, every CPU is busy anyway
            if realtime:
                release_realtime_priority()
        else:
            awake, notice = hold_cpus_awake(executable)
            for line in (notice, share_loop_cpu(executable)):
                if line:
                    nodes[0].get_logger().info(line)
        with compose(nodes) if compose is not None else nullcontext():
            for node in nodes:
                executor.add_node(node)
            starting = False
            nodes[0].run(executor, stop)
    except (ValueError, ParameterException) as error:
        if not starting:  # a fault at run time: its traceback
            raise
        print(f"error: {error}", file=sys.stderr)  # say which value, exit non-zero
        return 2
    finally:
        executor.shutdown()
        for node in nodes:
            node.destroy_node()
        rclpy.try_shutdown()
        if awake is not None:
            os.close(awake)
    return 0
