"""plant: the simulated stage at a fixed rate; applies the latest voltage_command (zero-order hold).

Publishes ``displacement`` (sensor_msgs/JointState, joint 'stage', stamp = sampling instant) at
t_k = t0 + k / rate, k = 0 being the initial state, its effort the command [V] the stage held
over [t_k-1, t_k] (0 at k = 0; a D/A's readback: which command a late one left in force);
subscribes ``voltage_command`` (std_msgs/Float64) and, in real time,
``voltage_command_forecast`` (eq. (P1)): a step whose command is late takes the one the
controller predicted for it. Service ``~/reset`` (std_srvs/Trigger). With no command for
``command_timeout`` the stage gets 0 V: a dead controller must not leave its last voltage on.
Stale steps (no fresh command), dropped commands and timeouts are reported on /diagnostics;
a second publisher of ``voltage_command`` (a second controller started beside the launch) is
logged once (WARN) and an ERROR there while it lasts (looked at each diagnostics period).
The node converts messages and runs the loop; its PlantRuntime (piezo_control.
plant.runtime) holds the stage, the command input and the load schedule.

``clock_mode: lockstep`` runs on sim time instead (see piezo_control.ros.lockstep): the plant
publishes ``/clock``, stamps t_k = k / rate from 0 and steps once the command of the previous
sample has arrived, as fast as the loop allows; ``displacement`` then keeps all (a recorder on
sim time gets every sample), and before the plant exits after its episode each subscriber has
acknowledged them. With ``lockstep_start: on_request`` it runs one episode per
``~/run_episode`` call (std_srvs/Trigger): the stage reset with the current ``seed`` and
``load_schedule``, ``lockstep_duration`` of sim time from 0.

A ``preset`` of several axes (piezo_control.plant.axes) runs on the wall clock: ``displacement``
names all of ``joints``, a position and an effort each, and the commands come together on
``voltage_commands`` (std_msgs/Float64MultiArray, one entry a joint), the forecast naming all of
``joints`` too (a command a joint in each point); its runtime is a MultiAxisPlantRuntime
(piezo_control.plant.axes_runtime).
"""

from __future__ import annotations

import time
from dataclasses import replace
from functools import partial

from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64, Float64MultiArray
from std_srvs.srv import Trigger
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.params.interface import (
    CLOCK,
    DISPLACEMENT,
    REFERENCE,
    VOLTAGE_COMMAND,
    VOLTAGE_COMMAND_FORECAST,
    VOLTAGE_COMMANDS,
)
from piezo_control.plant.axes_runtime import MultiAxisPlantRuntime
from piezo_control.plant.config import ClockMode, LockstepStart, PlantConfig
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.ros.diagnostics import DiagnosticsPublisher, publisher_counts
from piezo_control.ros.executor import DeadlineLoop, PiezoNode, StopFlag
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.lockstep import LockstepLoop
from piezo_control.ros.messages import input_history, read_raw, stream_history
from piezo_control.ros.parameter_requests import ServingExecutor
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters
from piezo_control.ros.timing_probe import TimingProbe
from piezo_control.safety.diagnostics import Report

CONTROLLER_POLL = 0.01  # [s] while the plant waits for a controller


class PlantNode(PiezoNode):
    """The simulated stage at a fixed rate, on the wall clock or in lockstep (the module's
    docstring).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub (nodes/loop.py); None: every topic over DDS.
    """

    def __init__(self, hub: Hub | None = None) -> None:
        super().__init__("plant", hub)
        self.build(declare_parameters(self, PlantConfig))
        accept_parameter_sets(self, PlantConfig, self.runtime.configure)

    def build(self, config: PlantConfig, active: bool = True) -> None:
        """The runtime of ``config`` (the stage compiled), the topics, services and loop."""
        axes = config.multi_axis
        self.runtime = (MultiAxisPlantRuntime if axes else PlantRuntime)(config, self.log_event,
                                                                         active)
        self.publisher = self.hub.create_publisher(self, JointState, DISPLACEMENT,
                                                   stream_history(self))
        self.joints = list(config.joints) if axes else [config.joint]
        self.displacement_writer = cdr.JointStateWriter(self.joints, frame_id=config.joint,
                                                        efforts=len(self.joints))
        self.command_topic = VOLTAGE_COMMANDS if axes else VOLTAGE_COMMAND
        # a forecast of several joints has a command a joint in each point
        self.parse_forecast = (partial(cdr.parse_command_forecast, efforts=len(self.joints))
                               if axes else cdr.parse_command_forecast)
        self.command_subscription = (
            self.create_subscription(Float64MultiArray, VOLTAGE_COMMANDS, self._on_commands,
                                     input_history(self)) if axes else
            self.hub.create_subscription(self, Float64, VOLTAGE_COMMAND, self._on_command,
                                         input_history(self)))
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.diagnostics = DiagnosticsPublisher(self, self._report, config.joint)
        if config.clock_mode is ClockMode.LOCKSTEP:
            on_request = config.lockstep_start is LockstepStart.ON_REQUEST
            self.loop = LockstepLoop(
                self, config.rate, self._tick, lambda: self.runtime.fresh, self._peers_ready,
                lambda timeout: self.publisher.wait_for_all_acked(Duration(seconds=timeout)),
                config.lockstep_timeout, config.episode_samples, on_request,
                self._peers_in_process)
            if on_request:
                self.create_service(Trigger, "~/run_episode", self._on_run_episode)
        else:
            self.loop = DeadlineLoop(self, config.rate, self._tick_axes if axes else self._tick,
                                     ready=lambda: self.runtime.ready_to_step,
                                     grace=config.command_grace)
            self.hub.create_subscription(self, JointTrajectory, VOLTAGE_COMMAND_FORECAST,
                                         self._on_forecast, input_history(self))
        self.probe = TimingProbe(config.timing_output) if config.timing_output else None
        if self.probe is not None:
            self.loop.tick = self.probe.wrap(self.loop.tick)

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Wait for the first command if ``wait_for_controller`` (on the wall clock), then run
        the loop until ``stop``."""
        if isinstance(self.loop, DeadlineLoop) and self.runtime.config.wait_for_controller:
            self.get_logger().info("waiting for the first voltage_command")
            while not stop and not self.runtime.fresh:
                executor.spin_once(timeout_sec=CONTROLLER_POLL)
        if not stop:
            self.get_logger().info(self.runtime.sampling())
        super().run(executor, stop)

    def _report(self) -> Report:
        """The command input's health, voltage_command's publishers looked at first (once a
        diagnostics period: a graph query, never per sample), and in real time the ticks the
        loop skipped: it fell more than DeadlineLoop.max_lag periods behind (the process got no
        CPU for that long)."""
        self.runtime.publishers.on_publishers(publisher_counts(self, (self.command_topic,)))
        report = self.runtime.report()
        if not isinstance(self.loop, DeadlineLoop):
            return report
        return replace(report, values={**report.values, "skipped_ticks": str(self.loop.skipped)})

    def _peers_ready(self) -> bool:
        return (self.publisher.get_subscription_count()
                >= self.runtime.config.lockstep_subscribers
                and self.command_subscription.get_publisher_count() > 0)

    def _peers_in_process(self) -> bool:
        """Whether the lockstep links are all handed over in this process (the loop
        composition): /clock, the command, the references between the other nodes, and the
        lockstep_subscribers displacement subscriptions."""
        composed = [self.hub.composed(self, topic)
                    for topic in (DISPLACEMENT, CLOCK, VOLTAGE_COMMAND, REFERENCE)]
        return (all(composed) and len(self.hub.readers.get(composed[0], ()))
                >= self.runtime.config.lockstep_subscribers)

    def _on_command(self, data: bytes | None, command: float | None = None) -> None:
        now = time.monotonic()
        try:
            self.runtime.on_command(
                read_raw(data, cdr.parse_float64, Float64) if command is None else command, now)
        except cdr.CdrError:
            self.runtime.malformed_command()
        if self.probe is not None:
            self.probe.arrived(now)

    def _on_commands(self, message: Float64MultiArray) -> None:
        now = time.monotonic()
        self.runtime.on_commands(message.data, now)
        if self.probe is not None:
            self.probe.arrived(now)

    def _on_forecast(self, data: bytes | None, forecast: tuple | None = None) -> None:
        """Kept by its stamp; the rest is read only if a late command needs it."""
        if forecast is not None:
            stamp_ns, names, offsets, commands = forecast
            self.runtime.on_forecast(stamp_ns, lambda: (names, offsets, commands))
            return
        try:
            stamp_ns = read_raw(data, cdr.parse_stamp, JointTrajectory)
        except cdr.CdrError:
            self.runtime.malformed_forecast()
            return
        self.runtime.on_forecast(
            stamp_ns, lambda: read_raw(data, self.parse_forecast, JointTrajectory)[1:])

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if isinstance(self.loop, LockstepLoop) and self.loop.running:
            response.message = "refused: a lockstep episode is running"
            return response
        self.runtime.restart()
        response.success = True
        response.message = "stage at rest at 0 V, counters cleared"
        return response

    def _on_run_episode(self, request: Trigger.Request,
                        response: Trigger.Response) -> Trigger.Response:
        samples = self.runtime.config.episode_samples
        if samples <= 0:
            response.message = "refused: lockstep_duration is 0"
            return response
        try:
            self.loop.request(samples)
        except RuntimeError as error:
            response.message = f"refused: {error}"
            return response
        self.runtime.restart()
        response.success = True
        response.message = f"episode {self.loop.episodes + 1}: {samples} samples from sim time 0"
        return response

    def _tick(self, k: int, stamp_ns: int) -> None:
        if (reading := self.runtime.tick(k, time.monotonic(), stamp_ns)) is None:
            return  # inactive
        positions = (float(reading),)
        self.publisher.publish_values((stamp_ns, self.joints, positions),
                                      self.displacement_writer.pack, stamp_ns, positions,
                                      (float(self.runtime.applied),))


    def _tick_axes(self, k: int, stamp_ns: int) -> None:
        if (positions := self.runtime.tick(k, time.monotonic(), stamp_ns)) is None:
            return  # inactive
        self.publisher.publish_values((stamp_ns, self.joints, positions),
                                      self.displacement_writer.pack, stamp_ns, positions,
                                      self.runtime.applied)


def main(args: list[str] | None = None) -> int:
    """Run the plant until SIGINT or SIGTERM (in lockstep with a lockstep_duration and
    lockstep_start on_peers: until its episode ends).

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((PlantNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
