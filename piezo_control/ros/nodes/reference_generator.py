"""reference_generator: publishes the reference xm, xm', xm'' at a fixed rate.

``reference`` is trajectory_msgs/JointTrajectory with one point for joint 'stage', stamped with
the instant it is evaluated at. Time runs from node start and is never restarted, so changing
the waveform live keeps the phase continuous. In real time each reference goes out ``preview``
seconds before its instant (the first tick sends all up to then); the generator wakes every
``publish_period`` and sends every reference due by then.

With ``use_sim_time: true`` (lockstep, see piezo_control.ros.lockstep) it has no loop of its own:
each ``/clock`` t_k is answered with the references up to t_k+REFERENCE_LOOKAHEAD not sent yet,
stamped with their instants and evaluated there, the waveform's time being sim time (as in the
offline core). A /clock that repeats or goes back starts the answers again from there (a new
lockstep episode). The node converts messages; its ReferenceRuntime (piezo_control.
references.runtime) holds the waveform and decides which references to send.

A scan (``waveform`` raster, spiral or lissajous; real time only) sends one point a reference
naming both ``joints``, switched live to and from the other waveforms like them.
"""

from __future__ import annotations

from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.params.interface import CLOCK, REFERENCE, STREAM_DEPTH
from piezo_control.references.config import ReferenceConfig
from piezo_control.references.runtime import ReferenceRuntime
from piezo_control.ros.executor import DeadlineLoop, PiezoNode
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.lockstep import REFERENCE_LOOKAHEAD
from piezo_control.ros.messages import read_raw, stream_history
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters


class ReferenceGeneratorNode(PiezoNode):
    """The reference xm, xm', xm'' at a fixed rate, or per /clock under sim time (the module's
    docstring).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub (nodes/loop.py); None: every topic over DDS.
    """

    def __init__(self, hub: Hub | None = None) -> None:
        super().__init__("reference_generator", hub)
        config = declare_parameters(self, ReferenceConfig)
        sim_time = self.get_parameter("use_sim_time").value
        lookahead = REFERENCE_LOOKAHEAD if sim_time else config.preview_samples
        self.runtime = ReferenceRuntime(config, lookahead, self.log_event, scans=not sim_time)
        accept_parameter_sets(self, ReferenceConfig, self.runtime.configure)
        self.publisher = self.hub.create_publisher(self, JointTrajectory, REFERENCE,
                                                   stream_history(self))
        self.joints = [config.joint]
        self.reference_writer = cdr.TrajectoryPointWriter(self.joints)
        self.scan_joints = list(config.joints)
        self.scan_writer = cdr.TrajectoryPointWriter(self.scan_joints)
        if sim_time:
            self.hub.create_subscription(self, Clock, CLOCK, self._on_clock, STREAM_DEPTH)
            return
        # Each point carries xm, xm' and xm'' of its nominal instant, so wake-up jitter does no
        # harm here: the coarse wait leaves the CPU to the plant and the controller.
        self.loop = DeadlineLoop(self, config.rate / config.publish_samples, self._tick,
                                 precise=False)
        self.get_logger().info(
            f"real time: wakes every {config.publish_samples / config.rate:g} s and sends the"
            f" references of the next {config.preview_samples / config.rate:g} s not sent yet"
            " (publish_period, preview), one message a reference")

    def _on_clock(self, data: bytes | None, clock_ns: int | None = None) -> None:
        if clock_ns is None:
            clock_ns = read_raw(data, cdr.parse_clock, Clock)
        for stamp_ns, xm, velocity, acceleration in self.runtime.points(
                self.runtime.on_clock(clock_ns)):
            self._publish(stamp_ns, xm, velocity, acceleration, stamp_ns)  # evaluated at its stamp

    def _tick(self, tick: int, stamp_ns: int) -> None:
        k, due = self.runtime.wake(tick)
        if self.runtime.config.scan is not None:
            for ahead_k in due:
                values, t_ns = self.runtime.scan_point(ahead_k)
                stamp = stamp_ns + round((ahead_k - k) * self.runtime.period * 1e9)
                self.publisher.publish_values((stamp, self.scan_joints, values),
                                              self.scan_writer.pack, stamp, *values, t_ns)
            return
        for ahead_k in due:
            point, t_ns = self.runtime.point(ahead_k)
            self._publish(stamp_ns + round((ahead_k - k) * self.runtime.period * 1e9), *point,
                          t_ns)

    def _publish(self, stamp_ns: int, xm: float, velocity: float, acceleration: float,
                 t_ns: int) -> None:
        """The reference xm, xm', xm'' stamped ``stamp_ns``, evaluated at ``t_ns``."""
        values = ((xm,), (velocity,), (acceleration,))  # floats: compiled code's results
        self.publisher.publish_values((stamp_ns, self.joints, values), self.reference_writer.pack,
                                      stamp_ns, *values, t_ns)


def main(args: list[str] | None = None) -> int:
    """Run the reference generator until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((ReferenceGeneratorNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
