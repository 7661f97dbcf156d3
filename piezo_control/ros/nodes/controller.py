"""controller: one command per displacement sample, PI or adaptive, gains live as parameters.

Subscribes ``displacement`` (sensor_msgs/JointState) and ``reference``
(trajectory_msgs/JointTrajectory); publishes ``voltage_command`` (std_msgs/Float64) and
``controller_state`` (sensor_msgs/JointState: name = STATE_FIELDS, position = their values,
stamp = the sample's); in real time, after a command every ``forecast_period``,
``voltage_command_forecast`` (trajectory_msgs/JointTrajectory: the commands predicted for the
next samples, eq. (P1)), while someone subscribes. Malformed input is dropped and counted, never
acted on.

The node converts messages and calls its ControllerRuntime (piezo_control.
control.runtime), which makes every decision. The displacement watchdog runs on the node's
clock under sim time (a lockstep plant that pauses between episodes stops time, nothing is
late), on the monotonic clock otherwise. ``~/reset`` (std_srvs/Trigger) clears the integrator,
the estimates and the references: a new run. The reference generator of the node's namespace
is asked for its parameters once it answers, and followed through /parameter_events: the
learning takes the reference's period and shape from them.

With several ``joints`` (a stage of several axes, on the wall clock) it runs one law a joint,
each on its joint of ``displacement`` and ``reference`` decoupled by eq. (D1) (``coupling``),
and publishes their commands together on ``voltage_commands`` (std_msgs/Float64MultiArray), a
controller_state a joint (frame_id the joint's name) and the forecast of every joint (its
joint_names ``joints``, each point a command a joint); its runtime is a MultiJointRuntime
(piezo_control.control.joints_runtime), the learning's period the generator's (a scan's frame)
as for one joint.

Each accepted parameter set is logged once (INFO: ``set k1: 11.0 -> 12.0``). On /diagnostics,
once a second: the law and layers, the RMS tracking error and the time at a voltage limit of the
last second (WARN when saturated), and the publishers of displacement, reference and
voltage_command (ERROR while any has a second one: two loops on one stage).
"""

from __future__ import annotations

import struct
import time
from collections.abc import Callable

from rcl_interfaces.msg import ParameterEvent
from rcl_interfaces.srv import GetParameters
from rclpy.parameter import parameter_value_to_python
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.control.config import ControllerConfig
from piezo_control.control.joints_runtime import MultiJointRuntime
from piezo_control.control.runtime import ControllerRuntime, Output
from piezo_control.params.interface import (
    CONTROLLER_STATE,
    DISPLACEMENT,
    INPUT_DEPTH,
    REFERENCE,
    STATE_FIELDS,
    STREAM_DEPTH,
    VOLTAGE_COMMAND,
    VOLTAGE_COMMANDS,
)
from piezo_control.references.config import REFERENCE_PARAMS
from piezo_control.ros.diagnostics import DiagnosticsPublisher, publisher_counts
from piezo_control.ros.executor import PiezoNode
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.forecast_publisher import ForecastPublisher
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.messages import input_history, read_raw, stream_history
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters
from piezo_control.safety.diagnostics import Report

WATCHDOG_CHECK = 0.01  # [s] the hold comes at most this late after displacement_timeout
GENERATOR_POLL = 0.5  # [s] between looks for the reference generator's parameter service
# [bytes] where a serialized ParameterEvent's node name begins, its length first: after the
# encapsulation header (4) and the stamp (8)
PARAMETER_EVENT_NODE = 12


class ControllerNode(PiezoNode):
    """The controller: a command per displacement sample (the module's docstring).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub (nodes/loop.py); None: every topic over DDS.
    """

    def __init__(self, hub: Hub | None = None) -> None:
        super().__init__("controller", hub)
        self.build(declare_parameters(self, ControllerConfig))
        # Set requests run in the executor thread, so a set is applied between two samples.
        accept_parameter_sets(self, ControllerConfig, self.runtime.configure)

    def build(self, config: ControllerConfig, active: bool = True) -> None:
        """The runtime of ``config`` (the law compiled), the topics, services and timers."""
        sim_time = bool(self.get_parameter("use_sim_time").value)
        if len(config.joints) > 1:
            self._build_joints(config, sim_time, active)
            return
        history = stream_history(self)
        self.command_publisher = self.hub.create_publisher(self, Float64, VOLTAGE_COMMAND, history)
        self.state_publisher = self.hub.create_publisher(self, JointState, CONTROLLER_STATE,
                                                         history)
        self.state_writer = cdr.JointStateWriter(STATE_FIELDS, frame_id=config.joint)
        self.joints = [config.joint]
        self.forecast_publisher = ForecastPublisher(self, self.hub, self.joints)
        self.runtime = ControllerRuntime(
            config, sim_time=sim_time, clock=self._sim_now if sim_time else time.monotonic,
            listening=lambda: self.command_publisher.get_subscription_count() > 0,
            log=self.log_event, active=active)
        # Taken raw and parsed by the CDR codec: rclpy's conversions cost more than the law.
        self.hub.create_subscription(self, JointState, DISPLACEMENT, self._on_displacement,
                                     input_history(self))
        # Under sim time the references of the next REFERENCE_LOOKAHEAD samples come at once.
        self.hub.create_subscription(self, JointTrajectory, REFERENCE, self._on_reference,
                                     STREAM_DEPTH if sim_time else INPUT_DEPTH)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(WATCHDOG_CHECK, self._check_watchdog)
        self.diagnostics = DiagnosticsPublisher(self, self._report, config.joint)
        self._follow_generator()

    def _build_joints(self, config: ControllerConfig, sim_time: bool, active: bool) -> None:
        """Several joints: a MultiJointRuntime, voltage_commands (the module's docstring)."""
        if sim_time:
            raise ValueError("a controller of several joints runs on the wall clock only")
        self.joints = list(config.joints)
        history = stream_history(self)
        self.command_publisher = self.create_publisher(Float64MultiArray, VOLTAGE_COMMANDS,
                                                       history)
        self.state_publisher = self.hub.create_publisher(self, JointState, CONTROLLER_STATE,
                                                         history)
        self.state_writers = [cdr.JointStateWriter(STATE_FIELDS, frame_id=joint)
                              for joint in self.joints]
        self.forecast_publisher = ForecastPublisher(self, self.hub, self.joints)
        self.runtime = MultiJointRuntime(
            config, clock=time.monotonic, log=self.log_event, active=active,
            listening=lambda: self.command_publisher.get_subscription_count() > 0)
        self.hub.create_subscription(self, JointState, DISPLACEMENT, self._on_joints_displacement,
                                     input_history(self))
        self.hub.create_subscription(self, JointTrajectory, REFERENCE, self._on_joints_reference,
                                     INPUT_DEPTH)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.create_timer(WATCHDOG_CHECK, self._check_joints_watchdog)
        self.diagnostics = DiagnosticsPublisher(self, self._joints_report, config.joint)
        self._follow_generator()

    def _on_joints_displacement(self, data: bytes | None, sample: tuple | None = None) -> None:
        if sample is None:
            sample = parsed(data, cdr.parse_joint_state, JointState,
                            self.runtime.malformed_displacement)
        if sample is not None and (commands := self.runtime.on_displacement(*sample)) is not None:
            self.command_publisher.publish(Float64MultiArray(data=list(commands)))
            self.forecast_publisher.publish(sample[0], self.runtime.forecast(sample[0]))
            for writer, state in zip(self.state_writers, self.runtime.states):
                if state is not None:
                    self.state_publisher.publish_values(None, writer.pack, sample[0], state)
            self.serving.between_samples()

    def _on_joints_reference(self, data: bytes | None, reference: tuple | None = None) -> None:
        if reference is None:
            reference = parsed(data, cdr.parse_trajectory_point, JointTrajectory,
                               self.runtime.malformed_reference)
        if reference is not None:
            self.runtime.on_reference(*reference)

    def _check_joints_watchdog(self) -> None:
        if (commands := self.runtime.check_watchdog()) is not None:
            self.command_publisher.publish(Float64MultiArray(data=list(commands)))

    def _joints_report(self) -> Report:
        self.runtime.on_publishers(
            publisher_counts(self, (DISPLACEMENT, REFERENCE, VOLTAGE_COMMANDS)))
        return self.runtime.report()

    def _follow_generator(self) -> None:
        """The reference generator's parameters: asked once it answers, then its changes."""
        self.generator = f"{self.get_namespace().rstrip('/')}/reference_generator"
        # Raw: every node's sets come here (a storm's 200 a second on this node's own), and the
        # name is read before the rest is converted.
        name = self.generator.encode()
        self.generator_field = struct.pack("<I", len(name) + 1) + name + b"\0"  # as CDR has it
        self.create_subscription(ParameterEvent, "/parameter_events", self._on_parameter_event,
                                 100, raw=True)
        client = self.create_client(GetParameters, f"{self.generator}/get_parameters")
        names = list(REFERENCE_PARAMS)

        def answered(future) -> None:  # future: an rclpy Future
            if future.result() is not None:
                values = map(parameter_value_to_python, future.result().values)
                self.runtime.on_generator_parameters(dict(zip(names, values)))

        def ask() -> None:
            if client.service_is_ready():
                self.destroy_timer(asking)
                client.call_async(GetParameters.Request(names=names)).add_done_callback(answered)

        asking = self.create_timer(GENERATOR_POLL, ask)

    def _on_parameter_event(self, data: bytes) -> None:
        field = self.generator_field
        if (data[PARAMETER_EVENT_NODE:PARAMETER_EVENT_NODE + len(field)] == field
                or data[:2] != cdr.LITTLE_ENDIAN):  # (another byte order: converted to see)
            event = deserialize_message(data, ParameterEvent)
            if event.node != self.generator:
                return
            self.runtime.on_generator_parameters({
                p.name: parameter_value_to_python(p.value)
                for p in (*event.new_parameters, *event.changed_parameters)})

    def _report(self) -> Report:
        """The runtime's report, the publishers of the node's topics looked at first (once a
        diagnostics period: a graph query, never per sample)."""
        self.runtime.health.on_publishers(
            publisher_counts(self, (DISPLACEMENT, REFERENCE, VOLTAGE_COMMAND)))
        return self.runtime.report()

    def _sim_now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    # ``sample``, ``reference``: the parsed values, from a publisher of the process.
    def _on_displacement(self, data: bytes | None, sample: tuple | None = None) -> None:
        if sample is None:
            sample = parsed(data, cdr.parse_displacement, JointState,
                            self.runtime.malformed_displacement)
        if sample is not None and (output := self.runtime.on_displacement(*sample)) is not None:
            self._publish(output)

    def _on_reference(self, data: bytes | None, reference: tuple | None = None) -> None:
        if reference is None:
            reference = parsed(data, cdr.parse_trajectory_point, JointTrajectory,
                               self.runtime.malformed_reference)
        if reference is not None and (output := self.runtime.on_reference(*reference)) is not None:
            self._publish(output)

    def _publish(self, output: Output) -> None:
        stamp_ns, command, state = output
        self._publish_command(command)
        self.forecast_publisher.publish(stamp_ns, self.runtime.forecast(stamp_ns))
        self.state_publisher.publish_values(None, self.state_writer.pack, stamp_ns, state)
        if not self.runtime.sim_time:  # in lockstep the plant's turn serves them
            self.serving.between_samples()

    def _publish_command(self, command: float) -> None:
        command = float(command)
        self.command_publisher.publish_values(command, cdr.pack_float64, command)

    def _check_watchdog(self) -> None:
        command = self.runtime.check_watchdog()
        if command is not None:
            self._publish_command(command)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.runtime.reset()
        response.success = True
        response.message = "integrator, estimates and references reset, output 0 V"
        return response


def parsed(data: bytes | None, parse: Callable[[bytes], tuple], msg_type: type,
           malformed: Callable[[], None]) -> tuple | None:
    """The message's values, or None after counting it as malformed.

    Parameters
    ----------
    data : bytes or None
        The serialized message.
    parse : callable
        Its cdr parser.
    msg_type : type
        Its message class.
    malformed : callable
        Called for bytes no parser reads.

    Returns
    -------
    tuple or None
        What ``parse`` reads; None for a malformed message.
    """
    try:
        return read_raw(data, parse, msg_type)
    except cdr.CdrError:
        malformed()
        return None


def main(args: list[str] | None = None) -> int:
    """Run the controller until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((ControllerNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
