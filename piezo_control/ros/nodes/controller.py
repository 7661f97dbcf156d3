"""controller: one command per displacement sample, PI or adaptive, gains live as parameters.

Subscribes ``displacement`` (sensor_msgs/JointState) and ``reference``
(trajectory_msgs/JointTrajectory); publishes ``voltage_command`` (std_msgs/Float64) and
``controller_state`` (sensor_msgs/JointState: name = STATE_FIELDS, position = their values,
stamp = the sample's). Malformed input is dropped and counted, never acted on.

The displacement watchdog runs on the node's clock under sim time (a lockstep plant that pauses
between episodes stops time, nothing is late), on the monotonic clock otherwise. ``~/reset``
(std_srvs/Trigger) clears the integrator, the estimates and the references: a new run.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.core import safety
from piezo_control.core.control_laws import STATE_FIELDS, Controller
from piezo_control.core.interface import JOINT, STREAM_DEPTH
from piezo_control.core.parameters import CONTROLLER_PARAMS, Value
from piezo_control.core.waveforms import ReferencePoint
from piezo_control.ros.diagnostics import DiagnosticsPublisher
from piezo_control.ros.executor import PiezoNode
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.lockstep import ReferenceBuffer
from piezo_control.ros.messages import read_raw, stream_depth
from piezo_control.ros.parameters import ParameterBinding

WATCHDOG_CHECK = 0.01  # [s] the hold comes at most this late after displacement_timeout
# A reference older than this is held, not extrapolated further: its generator has stopped or
# stalled, and a square edge's jerk makes long extrapolations wrong.
MAX_EXTRAPOLATION = 0.002  # [s]


Sample = tuple[int, list[str], tuple[float, ...]]  # cdr.parse_joint_state: stamp, names, positions


def _component(values: Sequence[float], index: int) -> float:
    """A trajectory field that may be left empty (e.g. positions only): empty means 0."""
    return float(values[index]) if len(values) > index else 0.0


class ControllerNode(PiezoNode):
    def __init__(self) -> None:
        super().__init__("controller")
        # The binding validates the launch values; its set callback is live only from here on.
        self.params = ParameterBinding(self, CONTROLLER_PARAMS, self._configure)
        self.controller = Controller(self.params.values)
        self.period = float(self.params.values["period"])
        self.reference: ReferencePoint | None = None
        self.reference_stamp_ns = 0
        # Under sim time (lockstep) sample t_k takes the reference stamped t_k; a sample that
        # comes before its reference waits here. In real time the latest reference is used.
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.now = self._sim_now if self.sim_time else time.monotonic
        self.references = ReferenceBuffer()
        self.pending: Sample | None = None
        # In real time the law runs once voltage_command has a subscriber: a controller (re)started
        # into a running loop hears samples before the plant hears it, and would wind up against
        # a stage its commands do not reach. (In lockstep the plant's links match first.)
        self.heard = self.sim_time
        self.input = self._new_input()
        self.dropped_reference = 0
        depth = stream_depth(self)
        self.command_publisher = self.create_publisher(Float64, "voltage_command", depth)
        self.state_publisher = self.create_publisher(JointState, "controller_state", depth)
        self.state_writer = cdr.JointStateWriter(STATE_FIELDS, frame_id=JOINT)
        # Taken raw and parsed by the CDR codec: rclpy's conversions cost more than the law.
        self.create_subscription(JointState, "displacement", self._on_displacement, 10, raw=True)
        # Under sim time the references of the next REFERENCE_LOOKAHEAD samples come at once.
        self.create_subscription(JointTrajectory, "reference", self._on_reference,
                                 STREAM_DEPTH if self.sim_time else 10, raw=True)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(WATCHDOG_CHECK, self._check_watchdog)
        self.diagnostics = DiagnosticsPublisher(
            self, lambda: self.input.report(self.dropped_reference), JOINT)

    def _new_input(self) -> safety.DisplacementInput:
        return safety.DisplacementInput(self.controller, JOINT,
                                        float(self.params.values["displacement_timeout"]),
                                        self.period)

    def _sim_now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _check_watchdog(self) -> None:
        stopped = self.input.check(self.now())  # displacement stopped: the stage goes safe
        if stopped:
            self.get_logger().warning(self.input.report(self.dropped_reference).message)
        # In real time the safe output is repeated for as long as no displacement comes (before
        # the first sample too): a plant (re)started into the loop samples only once it hears a
        # command, so the law cannot wind up against a stage its commands do not reach yet.
        # Under sim time once, as a stopped clock means nothing is late.
        if stopped or (not self.sim_time and self.input.holding):
            self.command_publisher.publish(cdr.pack_float64(self.input.safe_output))

    def _configure(self, changes: dict[str, Value]) -> None:
        # Runs in the executor thread between two samples, so a set is applied between them.
        self.controller.configure(changes)

    def _on_reference(self, data: bytes) -> None:
        try:
            stamp_ns, names, point = read_raw(data, cdr.parse_trajectory_point,
                                                         JointTrajectory)
        except cdr.CdrError:
            names, point = [], ()
        index = names.index(JOINT) if JOINT in names else -1
        if index < 0 or not point or len(point[0]) <= index:  # no position for the joint
            self.dropped_reference += 1
            return
        candidate = ReferencePoint(*(_component(values, index) for values in point))
        if not all(map(math.isfinite, candidate)):
            self.dropped_reference += 1
            return
        self.reference, self.reference_stamp_ns = candidate, stamp_ns
        if self.sim_time:
            self.references.add(stamp_ns, candidate)
            if self.pending is not None and self.references.ready(self.pending[0]):
                pending, self.pending = self.pending, None
                self._on_sample(*pending)

    def _on_displacement(self, data: bytes) -> None:
        try:
            sample = read_raw(data, cdr.parse_joint_state, JointState)
        except cdr.CdrError:
            self.input.malformed()
            return
        if self.sim_time and not self.references.ready(sample[0]):
            self.pending = sample  # its reference is on the way (lockstep)
            return
        self._on_sample(*sample)

    def _on_sample(self, stamp_ns: int, names: list[str], positions: tuple[float, ...]) -> None:
        sample = self.input.accept(names, positions, stamp_ns, self.now())
        if sample is None:
            return  # malformed, duplicate or out of order: counted, never acted on
        x1, dt = sample
        if not self.heard:
            self.heard = self.command_publisher.get_subscription_count() > 0
            if not self.heard:
                if not self.input.resuming:  # the first such sample
                    self.get_logger().info("no subscriber of voltage_command yet: holding"
                                           f" {self.input.safe_output:g} V, the law waits")
                self.input.unheard()
                self._publish(self.input.safe_output, stamp_ns)
                return
            self.get_logger().info("voltage_command has a subscriber: the law runs")
        # Until a reference arrives, hold the stage where the first sample found it: a fixed
        # target, so the integrator and the estimates cannot drift (following x1 would).
        if self.reference is None:
            self.reference, self.reference_stamp_ns = ReferencePoint(x1, 0.0, 0.0), stamp_ns
        if self.sim_time:
            reference = self.references.take(stamp_ns)
        else:  # the latest reference, advanced to this sample's instant
            ahead = (stamp_ns - self.reference_stamp_ns) * 1e-9
            reference = self.reference.extrapolated(min(max(ahead, 0.0), MAX_EXTRAPOLATION))
        self._publish(self.input.command(reference, x1, dt), stamp_ns)

    def _publish(self, command: float, stamp_ns: int) -> None:
        self.command_publisher.publish(cdr.pack_float64(command))
        self.state_publisher.publish(self.state_writer.pack(stamp_ns,
                                                             self.controller.state_values()))

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.controller.reset()
        self.input = self._new_input()
        self.dropped_reference = 0
        self.reference, self.references, self.pending = None, ReferenceBuffer(), None
        response.success = True
        response.message = "integrator, estimates and references reset, output 0 V"
        return response


def main(args: list[str] | None = None) -> int:
    return run_nodes((ControllerNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
