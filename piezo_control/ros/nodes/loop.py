"""loop: the plant, the controller and the reference generator in one process, handing each sample
over in memory (piezo_control.ros.intra_process), as rclcpp's components do with intra-process
communication on.

Each is the node ``ros2 run`` starts alone, with its names, parameters, services and topics; the
``-p`` values go to every node of the process. Real time by default: the plant's DeadlineLoop
drives the process, and the reference generator's ticks come from it, each reference just before
the sample of its instant. Lockstep with ``-p clock_mode:=lockstep -p use_sim_time:=true``: the
nodes' clocks follow the plant's /clock directly, not through DDS. DDS still carries every topic
to subscribers outside the process, and only to them. ``lockstep_loop`` is the same composition
that refuses the wall clock.

``-p record:=DIR`` (a parameter of the composition's own node ``loop``; empty: nothing recorded)
adds the recorder node (``/recorder``, nodes/recorder.py) to the process, writing the loop's
topics from the in-process stream to the bag DIR: the bag a recorder in its own process writes,
but for the log times.
"""

from __future__ import annotations

from collections.abc import Callable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from functools import partial

from rclpy.clock import ClockType
from rclpy.parameter import Parameter
from rclpy.time import Time

from piezo_control.bags import cdr
from piezo_control.params import interface
from piezo_control.params.config import Config, parameter
from piezo_control.references.config import REFERENCE_PARAMS
from piezo_control.ros.executor import DeadlineLoop, PiezoNode
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.lockstep import LockstepLoop
from piezo_control.ros.nodes.controller import ControllerNode
from piezo_control.ros.nodes.plant import PlantNode
from piezo_control.ros.nodes.recorder import RecorderNode
from piezo_control.ros.nodes.reference_generator import ReferenceGeneratorNode
from piezo_control.ros.parameters import declare_parameters
from piezo_control.ros.realtime import on_deadlines

# What the nodes of the process hand each other in memory: every per-sample topic and /clock.
COMPOSED_TOPICS = (*interface.LOOP_TOPICS, interface.VOLTAGE_COMMAND_FORECAST, interface.CLOCK)


@dataclass(frozen=True)
class LoopConfig(Config):
    """The parameters of the composition's own node."""

    record: str = parameter("", "", "bag directory the process records the loop's topics to (its"
                            " node /recorder); empty: nothing recorded", read_only=True)


class LoopNode(PiezoNode):
    """The composition's own node, as rclcpp's component container: it holds ``record``, which
    the composed nodes do not declare (a ``-p`` value goes to every node of the process).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub.
    """

    def __init__(self, hub: Hub | None = None) -> None:
        super().__init__("loop", hub)
        self.config = declare_parameters(self, LoopConfig)


class FollowerTicks:
    """A tick of the plant's DeadlineLoop that first runs the reference generator's ticks due by
    the sample's instant (at equal rates one, stamped as the sample): one thread drives both
    loops, and each reference is in before the sample it belongs to.

    Parameters
    ----------
    follower : DeadlineLoop
        The reference generator's loop, never run itself: its ticks and ``skipped``.
    lead : callable
        The plant's ``tick(k, stamp_ns)``.
    """

    def __init__(self, follower: DeadlineLoop, lead: Callable[[int, int], None]) -> None:
        self.follower = follower
        self.lead = lead
        self.period_ns = round(follower.period * 1e9)
        self.origin_ns: int | None = None
        self.k = 0  # the follower's next tick

    def __call__(self, k: int, stamp_ns: int) -> None:
        if self.origin_ns is None:
            self.origin_ns = stamp_ns
        due = (stamp_ns - self.origin_ns) // self.period_ns
        if due - self.k > self.follower.max_lag:  # the plant skipped ticks: so does the follower
            self.follower.skipped += due - self.k
            self.k = due
        while self.k <= due:
            self.follower.tick(self.k, self.origin_ns + self.k * self.period_ns)
            self.k += 1
        self.lead(k, stamp_ns)


class SimClock:
    """The plant's /clock for the nodes of the process on sim time, instead of their time
    sources' DDS subscriptions: one in-process reader takes each /clock, and ``seconds`` reads
    the last without a call into rclpy (the controller's watchdog clock). :meth:`push` sets the
    nodes' clocks to it before a turn of the executor, where all that reads them runs (timers,
    diagnostics, parameter events), once the timers due at the time set before have run: each
    setting queues in the executor an event per clock and a call of every timer due, run or
    not, and an episode's turns (every SERVE_EVERY, ros/lockstep.py) serve a callback or two:
    set at each /clock, the queue would outgrow the turns and every other event wait behind it.

    Parameters
    ----------
    nodes : list of PiezoNode
        The composed nodes; the /clock subscriptions of those on sim time are removed.
    hub : Hub
        The composition's hub, which hands /clock over.
    """

    def __init__(self, nodes: list[PiezoNode], hub: Hub) -> None:
        self.ns = 0  # an unset ROS time override reads 0 too
        self.pushed_ns = 0  # the time the clocks were set to
        self.clocks = []
        self.nodes = []  # those on sim time
        for node in nodes:
            if not node.get_parameter("use_sim_time").value:
                continue
            for subscription in list(node.subscriptions):
                if subscription.topic_name == interface.CLOCK:
                    node.destroy_subscription(subscription)
            self.clocks.append(node.get_clock())
            self.nodes.append(node)
        if self.clocks:
            hub.add_reader(nodes[0], interface.CLOCK, self.set)

    def set(self, data: bytes | None, ns: int | None = None) -> None:
        """Take a /clock.

        Parameters
        ----------
        data : bytes or None
            Its CDR bytes.
        ns : int, optional
            [ns] its time, from a publisher of the process; None: read from ``data``.
        """
        self.ns = cdr.parse_clock(data) if ns is None else ns

    def push(self) -> None:
        """Set every node's clock to the last /clock, if it changed since and no timer on sim
        time is still due (the executor has yet to run it)."""
        if self.ns == self.pushed_ns or any(
                timer.is_ready() for node in self.nodes for timer in node.timers
                if timer.clock is node.get_clock()):
            return
        self.pushed_ns = self.ns
        time = Time(nanoseconds=self.ns, clock_type=ClockType.ROS_TIME)
        for clock in self.clocks:
            clock.set_ros_time_override(time)

    def seconds(self) -> float:
        """[s] the last /clock."""
        return self.ns * 1e-9  # as the node's clock: get_clock().now().nanoseconds * 1e-9


@contextmanager
def compose(nodes: list[PiezoNode], hub: Hub, wall_clock: bool = True) -> Iterator[None]:
    """Join the made nodes into one loop, and add the recorder if ``record`` is set.

    Parameters
    ----------
    nodes : list of PiezoNode
        Plant, controller, reference generator and loop, as made; the recorder is appended.
    hub : Hub
        The composition's hub, which the nodes were made with.
    wall_clock : bool, optional
        False: only in lockstep.

    Yields
    ------
    None
        While the composition runs; the recorder's bag is closed after.

    Raises
    ------
    ValueError
        Some nodes on the wall clock and others not, or any with ``wall_clock`` False.
    """
    plant, controller, reference_generator, container = nodes
    on_time = [node.get_name() for node in (plant, controller, reference_generator)
               if on_deadlines(node)]
    if on_time and not wall_clock:
        raise ValueError(f"{', '.join(on_time)} would run on the wall clock: lockstep_loop runs"
                         " only in lockstep (the plant's clock_mode lockstep, use_sim_time true"
                         " for the others); `loop` runs in either")
    if on_time and len(on_time) < 3:
        raise ValueError(f"only {', '.join(on_time)} would run on the wall clock: in lockstep the"
                         " plant needs clock_mode lockstep and the others use_sim_time true")
    sim_clock = SimClock(nodes, hub)
    # The generator's parameters at once, as its own process's answer to the controller's
    # get_parameters: its declarations then reach the controller one /parameter_events message
    # each, and each only repeats a value known (no waveform of defaults and one more reset).
    controller.runtime.on_generator_parameters(
        {name: reference_generator.get_parameter(name).value for name in REFERENCE_PARAMS})
    if controller.runtime.sim_time:
        controller.runtime.clock = sim_clock.seconds
    if isinstance(plant.loop, DeadlineLoop) and reference_generator.loop is not None:
        plant.loop.tick = FollowerTicks(reference_generator.loop, plant.loop.tick)
    if isinstance(plant.loop, LockstepLoop):
        plant.loop.before_turn = sim_clock.push
    record = container.config.record
    recorder = None
    if record:  # wall-clock timers, as the recorder's own process has them
        recorder = RecorderNode(hub, parameter_overrides=[Parameter("output", value=record),
                                                          Parameter("use_sim_time", value=False)])
        nodes.append(recorder)
    try:
        yield
    finally:
        if recorder is not None:
            recorder.close()


def main(args: list[str] | None = None, wall_clock: bool = True) -> int:
    """Run the composition until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.
    wall_clock : bool, optional
        False: refuse to run on the wall clock (lockstep_loop).

    Returns
    -------
    int
        The exit status (2: a bad launch value or combination, said in one line).
    """
    hub = Hub(COMPOSED_TOPICS)
    # The plant first: its loop drives the executor the other nodes answer on.
    return run_nodes([partial(node, hub) for node in (PlantNode, ControllerNode,
                                                      ReferenceGeneratorNode, LoopNode)],
                     args, executable="loop", compose=lambda nodes: compose(nodes, hub, wall_clock))


def lockstep_main(args: list[str] | None = None) -> int:
    """lockstep_loop: the same composition, refusing to run on the wall clock.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status.
    """
    return main(args, wall_clock=False)


if __name__ == "__main__":
    raise SystemExit(main())
