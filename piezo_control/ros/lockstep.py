"""Lockstep simulation: the plant owns sim time and steps only once its command has come back.

Protocol (plant ``clock_mode: lockstep``, every other node ``use_sim_time: true``):

1. the plant waits until its own links are matched (``lockstep_subscribers`` subscriptions of
   ``displacement``, a publisher of ``voltage_command``, a subscription of ``/clock``), then
   leaves discovery ``SETTLE`` seconds to match the other nodes' links among themselves;
2. an episode: for k = 0, 1, ...: it publishes the sample stamped t_k = k T (T = 1 / rate,
   from 0), then, every CLOCK_EVERY samples, ``/clock`` = t_k; the reference generator answers
   each ``/clock`` with the references up to t_k+REFERENCE_LOOKAHEAD (so each is there before
   its sample comes; ``/clock`` is repeated while the plant waits for sample 0's command, in
   case a link matched late, and only then: a repeat is answered again and recorded twice);
   the controller computes u_k from the sample and the reference of the same stamp, and a
   sample whose reference is late waits for it;
3. the plant steps to t_k+1 once a command has arrived after it published sample k, or after
   ``lockstep_timeout`` seconds with the held command: counted in ``timeouts`` and logged;
4. an episode of N samples ends once the command of sample N-1 is in; the plant prints
   ``lockstep: N samples, M timeouts, W s`` (W: wall time since sim time 0) and publishes the
   same on ``~/lockstep_episode`` (diagnostic_msgs/DiagnosticStatus, latched);
5. a plant that exits after its episode first waits until every displacement subscriber has
   acknowledged every sample (ACK_TIMEOUT at most): a writer that goes away takes with it what
   a subscriber has not yet read off its socket, the last samples of a busy recorder.

Episodes start either once, when the peers are matched (``lockstep_start: on_peers``; with
``lockstep_duration`` set the plant exits after it), or on each ``~/run_episode`` call
(``on_request``): the plant then resets its stage and sim time restarts from 0, so one set of
running nodes serves many runs (``piezo_control.ros.session``). The controller and the
reference generator take a /clock that goes back to 0 as a new run.

Without a timeout every sample gets the command computed from it, whatever the load of the
machine, so a run equals the offline core's (piezo_control.analysis.simulation) and repeats exactly.
The per-sample publishers keep all in lockstep (piezo_control.ros.messages.stream_history): a
recorder on sim time, keeping all too, gets every sample however far behind it falls.
A command that arrives after its timeout is taken as the next sample's (Float64 carries no
stamp to tell), so a run with timeouts is neither: piezo_control.ros.session treats it as failed.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import serialize_message
from rosgraph_msgs.msg import Clock

from piezo_control.params.interface import CLOCK, STREAM_DEPTH
from piezo_control.ros.executor import PiezoNode, StopFlag
from piezo_control.ros.parameter_requests import ServingExecutor

# [s] after the plant's links match: the readers must match the writers too (none to wait for
# when every link of the protocol is handed over in the process)
SETTLE = 1.0
POLL = 0.01  # [s] spin timeout while waiting for peers
# [s] while sample 0's command is awaited, /clock is repeated this often: a reference generator
# whose /clock link matched late (graph counts run ahead of matching) still gets its tick.
CLOCK_REPEAT = 0.02
FIRST_ANSWER_TIMEOUT = 10.0  # [s]
# Samples from one /clock to the next. Every /clock costs three deliveries (the time sources of
# controller and reference generator, the reference generator's tick), a sample costs about six
# in all; sim time advancing in 10 ms steps is fine grain for the nodes' timers (>= 10 ms).
CLOCK_EVERY = 10
REFERENCE_LOOKAHEAD = 2 * CLOCK_EVERY  # [samples] references sent ahead of each /clock
# [s] of wall time between two turns of the executor when every answer is in at once (nodes
# handing samples over in the process): parameter requests, services and timers are served
# meanwhile. A turn took about 1.1 ms (the parameter services looked at, SERVE_BUDGET of
# callbacks, the diagnostics timers due): every 10 ms that was a tenth of an episode, every
# 25 ms it is 4-5 %, and a request from outside still waits 25 ms at most.
SERVE_EVERY = 2.5e-2
# A turn runs the callbacks due, one a spin_once(0), up to SERVE_LIMIT or for SERVE_BUDGET of
# wall time: an empty spin_once(0) and a short callback take alike (30-50 us), so the time spent
# is what ends a turn; ending it at the first slow call left requests waiting behind callbacks
# that each took longer, for over 10 s.
SERVE_LIMIT = 50
SERVE_BUDGET = 5e-4  # [s]
TIMEOUT_LOG_EVERY = 5.0  # [s] at most one timeout warning per this long (the count is exact)
# [s] a plant exiting after its episode waits this long at most for its samples' acknowledgement:
# a recorder that keeps all acknowledges a sample once it holds it, a dead one is dropped by DDS
# when its lease ends; one that does neither must not hold the plant forever.
ACK_TIMEOUT = 30.0
ACK_SLICE = 0.05  # [s] of waiting for acknowledgement between two turns of the executor
# The last episode's summary waits for a late subscriber, as a latched topic does in ROS 1.
LATCHED = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                     durability=DurabilityPolicy.TRANSIENT_LOCAL)


@dataclass(frozen=True)
class EpisodeSummary:
    """How one lockstep episode went: what a session (piezo_control.ros.session) checks before
    it trusts a run.

    Parameters
    ----------
    episode : int
        1, 2, ... per plant process.
    samples : int
        The samples stepped.
    timeouts : int
        The steps taken with the held command, its answer late.
    wall_time : float
        [s] of wall clock from sim time 0 to the last command.
    """

    episode: int
    samples: int
    timeouts: int
    wall_time: float

    def __str__(self) -> str:
        return f"lockstep: {self.samples} samples, {self.timeouts} timeouts, {self.wall_time:.3f} s"

    def to_status(self, name: str) -> DiagnosticStatus:
        """The summary as the plant publishes it on ``~/lockstep_episode``.

        Parameters
        ----------
        name : str
            The status's name (the plant's full name).

        Returns
        -------
        DiagnosticStatus
            WARN if a step timed out, else OK; the fields as key-value pairs.
        """
        values = {"episode": self.episode, "samples": self.samples, "timeouts": self.timeouts,
                  "wall_time": self.wall_time}
        return DiagnosticStatus(
            level=DiagnosticStatus.WARN if self.timeouts else DiagnosticStatus.OK, name=name,
            message=str(self), values=[KeyValue(key=k, value=repr(v)) for k, v in values.items()])

    @classmethod
    def from_status(cls, status: DiagnosticStatus) -> EpisodeSummary:
        """The summary of a status made by :meth:`to_status`.

        Parameters
        ----------
        status : DiagnosticStatus
            The status received.

        Returns
        -------
        EpisodeSummary
            Its fields.
        """
        values = {kv.key: kv.value for kv in status.values}
        return cls(int(values["episode"]), int(values["samples"]), int(values["timeouts"]),
                   float(values["wall_time"]))


class LockstepLoop:
    """Calls ``tick(k, stamp)`` with stamp t_k = k T on sim time, each once ``answered()``.

    The same contract as DeadlineLoop (piezo_control.ros.executor), so the plant's tick serves
    both clocks. ``on_request=False``: one episode of ``samples`` once the peers are matched,
    then ``run`` returns. ``on_request=True``: an episode per ``request(samples)``, until
    stopped (the caller resets what the episode starts from).

    Parameters
    ----------
    node : PiezoNode
        The plant node: it publishes /clock through its hub and ``~/lockstep_episode``.
    rate : float
        [Hz] the sample rate on sim time.
    tick : callable
        ``tick(k, stamp_ns)``: publish sample k, stamped ``stamp_ns`` [ns].
    answered : callable
        ``answered()``: whether the command of the last sample has come.
    peers_ready : callable
        ``peers_ready()``: whether the plant's own links are matched.
    acknowledged : callable
        ``acknowledged(timeout)``: whether every subscriber has acknowledged every sample,
        waiting ``timeout`` [s] at most.
    timeout : float
        [s] how long a step waits for its command before it takes the held one.
    samples : int, optional
        The samples of the one episode (``on_request=False``); 0: until stopped.
    on_request : bool, optional
        An episode per :meth:`request` instead of one at start.
    in_process : callable, optional
        ``in_process()``: whether every link of the protocol, the plant's and the other nodes'
        among themselves, is handed over in this process (a composition): then no DDS match is
        waited for once the plant's links are in; None: never.

    Attributes
    ----------
    before_turn : callable
        Called before each turn of the executor (a composition sets its nodes' clocks there,
        nodes/loop.py); by default nothing.
    """

    def __init__(self, node: PiezoNode, rate: float, tick: Callable[[int, int], None],
                 answered: Callable[[], bool], peers_ready: Callable[[], bool],
                 acknowledged: Callable[[float], bool], timeout: float, samples: int = 0,
                 on_request: bool = False, in_process: Callable[[], bool] | None = None,
                 ) -> None:
        self.node = node
        self.period_ns = round(1e9 / rate)
        self.tick = tick
        self.answered = answered
        self.peers_ready = peers_ready
        self.acknowledged = acknowledged
        self.timeout = timeout
        self.on_request = on_request
        self.in_process = in_process or (lambda: False)
        self.requested: int | None = None if on_request else samples
        self.running = False
        self.episodes = 0
        self.timeouts = 0
        self.clock_publisher = node.hub.create_publisher(node, Clock, CLOCK, STREAM_DEPTH)
        self.episode_publisher = node.create_publisher(DiagnosticStatus, "~/lockstep_episode",
                                                       LATCHED)
        self.clock = Clock()
        self.before_turn: Callable[[], None] = lambda: None
        self._last_warning = -float("inf")

    def _clock_bytes(self) -> bytes:
        return serialize_message(self.clock)

    def request(self, samples: int) -> None:
        """Start an episode of ``samples`` from sim time 0.

        Parameters
        ----------
        samples : int
            Its length (> 0).

        Raises
        ------
        RuntimeError
            An episode runs, or was asked for and has not started.
        """
        if self.running or self.requested is not None:
            raise RuntimeError("an episode is already running")
        self.requested = samples

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Wait for the peers, then run the episodes, until ``stop`` (or after the one, and its
        samples' acknowledgement).

        Parameters
        ----------
        executor : ServingExecutor
            Spun while a step waits, and in a turn every SERVE_EVERY when the answers come
            within the tick; it answers the parameter requests in each turn.
        stop : StopFlag
            Checked between two waits.
        """
        if not self._wait_for_peers(executor, stop):
            return
        while not stop:
            if self.requested is None:
                self._spin(executor, POLL)
                continue
            samples, self.requested = self.requested, None
            self._episode(executor, stop, samples)
            if not self.on_request:
                self._wait_for_acknowledgement(executor, stop)
                return

    def _episode(self, executor: ServingExecutor, stop: StopFlag, samples: int) -> None:
        self.running, self.timeouts = True, 0
        self.episodes += 1
        k, start = 0, time.monotonic()
        serve = start + SERVE_EVERY
        try:
            while not stop:
                if k > 0 and self.answered():  # composed: the answer came within the tick
                    if time.monotonic() >= serve:
                        self._serve(executor)
                        serve = time.monotonic() + SERVE_EVERY
                elif k > 0 and not self._wait_for_answer(executor, stop, k == 1):
                    if stop:
                        return
                    self._timed_out(k)
                if k == samples > 0:  # the last sample's command is in: done
                    return
                stamp_ns = k * self.period_ns
                # The sample first: the controller waits for it; /clock only asks the
                # reference generator for the references REFERENCE_LOOKAHEAD ahead.
                self.tick(k, stamp_ns)
                if k % CLOCK_EVERY == 0:  # one message, reused
                    self.clock.clock.sec, self.clock.clock.nanosec = divmod(stamp_ns, 10**9)
                    self.clock_publisher.publish_values(stamp_ns, self._clock_bytes)
                k += 1
        finally:  # a timeout must not go unnoticed: in the log and on the topic
            self.running = False
            summary = EpisodeSummary(self.episodes, k, self.timeouts, time.monotonic() - start)
            print(summary, flush=True)
            self.episode_publisher.publish(summary.to_status(self.node.get_fully_qualified_name()))

    def _spin(self, executor: ServingExecutor, timeout: float) -> None:
        self.before_turn()
        executor.spin_once(timeout_sec=timeout)

    def _serve(self, executor: ServingExecutor) -> None:
        end = time.perf_counter() + SERVE_BUDGET
        self.before_turn()
        executor.between_samples()
        for _ in range(SERVE_LIMIT):
            executor.spin_once(timeout_sec=0.0)
            if time.perf_counter() > end:
                return

    def _wait_for_peers(self, executor: ServingExecutor, stop: StopFlag) -> bool:
        logger = self.node.get_logger()
        logger.info("lockstep: waiting for a voltage_command publisher (the controller) and"
                    " lockstep_subscribers displacement subscriptions")
        while not stop and not (self.peers_ready()
                                and self.clock_publisher.get_subscription_count() > 0):
            self._spin(executor, POLL)
        settle_end = time.monotonic() + (0.0 if self.in_process() else SETTLE)
        while not stop and (left := settle_end - time.monotonic()) > 0.0:
            self._spin(executor, min(left, POLL))
        if not stop:
            logger.info("lockstep: peers matched, sim time starts at 0")
        return not stop

    def _wait_for_answer(self, executor: ServingExecutor, stop: StopFlag,
                         first: bool = False) -> bool:
        # The first answer also waits for discovery: the controller's time source can match
        # /clock a second or more before the reference generator's does, and sample 0 needs both.
        timeout = max(self.timeout, FIRST_ANSWER_TIMEOUT) if first else self.timeout
        deadline = time.monotonic() + timeout
        repeat = time.monotonic() + CLOCK_REPEAT if first else float("inf")
        while not self.answered():
            now = time.monotonic()
            if now >= deadline or stop:
                return False
            if now >= repeat:
                self.clock_publisher.publish(self.clock)
                repeat = now + CLOCK_REPEAT
            self._spin(executor, min(deadline, repeat) - now)
        return True

    def _wait_for_acknowledgement(self, executor: ServingExecutor, stop: StopFlag) -> None:
        # In slices, the executor turning between them: a subscriber of this process that keeps
        # all acknowledges only what its callbacks have made room for.
        start = time.monotonic()
        while not stop:
            if self.acknowledged(ACK_SLICE):
                self.node.get_logger().info(f"lockstep: every sample acknowledged by the"
                                            f" subscribers in {time.monotonic() - start:.3f} s")
                return
            if time.monotonic() - start >= ACK_TIMEOUT:
                self.node.get_logger().warning(
                    f"lockstep: samples still unacknowledged after {ACK_TIMEOUT} s; a subscriber"
                    " (a recorder) may miss the last ones")
                return
            self._spin(executor, 0.0)

    def _timed_out(self, k: int) -> None:
        self.timeouts += 1
        now = time.monotonic()
        if now - self._last_warning >= TIMEOUT_LOG_EVERY:
            self._last_warning = now
            self.node.get_logger().warning(
                f"lockstep: no command for sample {k - 1} within {self.timeout} s; stepping with"
                f" the held command ({self.timeouts} timeouts so far)")
