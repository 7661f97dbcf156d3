"""excitation: the open-loop record `piezo identify` fits, in place of the controller.

Answers each ``displacement`` sample (sensor_msgs/JointState) with the identification
program's command for it on ``voltage_command`` (std_msgs/Float64), as the controller answers
with its law: slow sines, a chirp, a small sweep, 0 V between them
(piezo_control.references.excitation). The program starts once ``voltage_command`` has
``subscribers`` subscriptions (the plant's and a recorder's), so the record has all of it; until
then the node holds 0 V, repeated every WAITING_REPEAT s until a sample comes (which starts a plant
that waits for a controller). It exits once the program's last command is out. Under sim time (a
lockstep plant) it only answers, and 0 V after the program until the plant's episode ends; give the
plant a ``lockstep_duration`` longer than the program (the node says its duration at start).
Malformed samples and samples of another joint are counted, reported on /diagnostics and not
answered. In real time, after a command every ``forecast_period``, it publishes
``voltage_command_forecast`` as the controller does (eq. (P1), its layout and stamps): the
program's own next commands, ``forecast_horizon`` of them, while someone subscribes; a plant whose
command is late steps on the program's command for that sample, and its effort says so.

    piezo run plant              # or the stage's driver, on the same topics
    piezo record ident           # until the excitation ends, then Ctrl-C
    piezo run excitation
    piezo identify ident --resonance --output identified.yaml
"""

from __future__ import annotations

import time

from rclpy.duration import Duration
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64

from piezo_control.bags import cdr
from piezo_control.params.interface import DISPLACEMENT, INPUT_DEPTH, VOLTAGE_COMMAND
from piezo_control.references.config import ExcitationConfig
from piezo_control.references.excitation import ExcitationRuntime
from piezo_control.ros.diagnostics import DiagnosticsPublisher
from piezo_control.ros.executor import IDLE_TIMEOUT, PiezoNode, StopFlag
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.forecast_publisher import ForecastPublisher
from piezo_control.ros.intra_process import Hub
from piezo_control.ros.lockstep import ACK_TIMEOUT
from piezo_control.ros.messages import read_raw, stream_history
from piezo_control.ros.parameter_requests import ServingExecutor
from piezo_control.ros.parameters import accept_parameter_sets, declare_parameters

WAITING_REPEAT = 0.01  # [s] between the 0 V commands before the first sample
WAITING_NOTE = 3.0  # [s] after start: what the program waits for, if it has not started
PLANT_GONE = 1.0  # [s] without a sample after the program, under sim time: the episode ended


class ExcitationNode(PiezoNode):
    """The identification program's command per displacement sample (the module's docstring).

    Parameters
    ----------
    hub : Hub, optional
        The composition's hub (nodes/loop.py); None: every topic over DDS.
    """

    def __init__(self, hub: Hub | None = None) -> None:
        super().__init__("excitation", hub)
        self.config = config = declare_parameters(self, ExcitationConfig)
        self.sim_time = bool(self.get_parameter("use_sim_time").value)
        self.runtime = ExcitationRuntime(config.period, config.amplitude, config.joint,
                                         None if self.sim_time else config.forecast)
        self.subscribers = config.subscribers
        self.publisher = self.hub.create_publisher(self, Float64, VOLTAGE_COMMAND,
                                                   stream_history(self))
        self.forecast = ForecastPublisher(self, self.hub, [config.joint])
        accept_parameter_sets(self, ExcitationConfig, self._configure)
        self.hub.create_subscription(self, JointState, DISPLACEMENT, self._on_displacement,
                                     INPUT_DEPTH)
        self.diagnostics = DiagnosticsPublisher(self, self.runtime.report, config.joint)
        self.waiting = None
        self.last_sample = time.monotonic()
        if not self.sim_time:
            self.waiting = self.create_timer(WAITING_REPEAT, self._hold)
        self.get_logger().info(self.runtime.describe())
        self.waiting_note = self.create_timer(WAITING_NOTE, self._note_waiting)

    def _note_waiting(self) -> None:
        """Said once, if the program has not started by then."""
        self.destroy_timer(self.waiting_note)
        if self.runtime.first_ns is None:
            count = self.publisher.get_subscription_count()
            self.get_logger().info(
                f"waiting for {self.subscribers} voltage_command subscriptions (the plant's, a"
                f" recorder's), {count} so far (-p subscribers:={max(count, 1)} starts with"
                " those)")

    def run(self, executor: ServingExecutor, stop: StopFlag) -> None:
        """Answer samples until the program's last command is out (under sim time: until the
        plant's episode ends), or ``stop``; under sim time then wait until the subscribers have
        every command (ACK_TIMEOUT at most)."""
        # Under sim time it answers 0 V after the program until the lockstep plant's episode
        # ends (a plant left without a command would wait lockstep_timeout for each sample),
        # and it ends with the episode.
        while not stop and not (self.runtime.done and not self.sim_time):
            executor.spin_once(timeout_sec=IDLE_TIMEOUT)
            if self.sim_time and self.runtime.first_ns is not None \
                    and time.monotonic() - self.last_sample > PLANT_GONE:
                break
        if not stop and self.runtime.first_ns is not None and not self.runtime.done:
            at = (self.runtime.latest + 1) * self.runtime.period
            self.get_logger().warning(
                f"the samples stopped at {at:.3f} s of the program's {self.runtime.duration:g} s:"
                " the record is incomplete (in lockstep: a longer lockstep_duration)")
        # Its last commands go with its writer unless the subscribers have them (a recorder).
        if not stop and self.sim_time \
                and not self.publisher.wait_for_all_acked(Duration(seconds=ACK_TIMEOUT)):
            self.get_logger().warning(f"commands still unacknowledged after {ACK_TIMEOUT} s; a"
                                      " subscriber (a recorder) may miss the last ones")

    def _on_displacement(self, data: bytes | None, sample: tuple | None = None) -> None:
        if sample is None:
            try:
                sample = read_raw(data, cdr.parse_joint_state, JointState)
            except cdr.CdrError:
                self.runtime.malformed()
                return
        if self.waiting is not None:
            self.destroy_timer(self.waiting)
            self.waiting = None
        ready = (self.runtime.first_ns is not None  # started: no graph query at 1 kHz
                 or self.publisher.get_subscription_count() >= self.subscribers)
        self.last_sample = time.monotonic()
        done = self.runtime.done
        command = self.runtime.on_displacement(sample[0], sample[1], ready)
        if command is not None:
            self._publish(command)
            self.forecast.publish(sample[0], self.runtime.forecast(sample[0]))
        if self.runtime.done and not done:
            counts = self.runtime.counts
            self.get_logger().info(
                f"program done: {counts['answered']} samples answered ({counts['late']} late,"
                f" {counts['malformed'] + counts['other_joint']} dropped); stop the recorder and"
                " run `piezo identify BAG`")

    def _configure(self, changes: dict) -> None:
        """A set of the live parameters (the forecast's); ValueError refuses it."""
        self.config = self.config.with_changes(changes)
        if self.runtime.forecast_config is not None:  # real time
            self.runtime.forecast_config = self.config.forecast

    def _hold(self) -> None:
        """0 V until the first sample; the plant, once the listeners are there."""
        if self.publisher.get_subscription_count() >= self.subscribers:
            self._publish(0.0)

    def _publish(self, command: float) -> None:
        self.publisher.publish_values(command, cdr.pack_float64, command)


def main(args: list[str] | None = None) -> int:
    """Run the excitation until its program ends, or until SIGINT or SIGTERM.

    Parameters
    ----------
    args : list of str, optional
        The command line with the ROS arguments; None: ``sys.argv``.

    Returns
    -------
    int
        The exit status (2: a bad launch value, said in one line).
    """
    return run_nodes((ExcitationNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
