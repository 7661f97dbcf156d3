"""plant: the simulated stage at a fixed rate; applies the latest voltage_command (zero-order hold).

Publishes ``displacement`` (sensor_msgs/JointState, joint 'stage', stamp = sampling instant) at
t_k = t0 + k / rate, k = 0 being the initial state; subscribes ``voltage_command``
(std_msgs/Float64). Service ``~/reset`` (std_srvs/Trigger). With no command for
``command_timeout`` the stage gets 0 V: a dead controller must not leave its last voltage on.
Stale steps (no fresh command), dropped commands and timeouts are reported on /diagnostics.

``clock_mode: lockstep`` runs on sim time instead (see piezo_control.ros.lockstep): the plant
publishes ``/clock``, stamps t_k = k / rate from 0 and steps once the command of the previous
sample has arrived, as fast as the loop allows. With ``lockstep_start: on_request`` it runs one
episode per ``~/run_episode`` call (std_srvs/Trigger): the stage reset with the current
``seed`` and ``load_schedule``, ``lockstep_duration`` of sim time from 0.
"""

from __future__ import annotations

import math
import time
from dataclasses import replace

from rclpy.executors import Executor
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64
from std_srvs.srv import Trigger

from piezo_control.bags import cdr
from piezo_control.core import safety
from piezo_control.core.interface import JOINT
from piezo_control.core.parameters import ParamSpec, Value, spec_table
from piezo_control.core.timing import TimingProbe
from piezo_control.ros.diagnostics import DiagnosticsPublisher
from piezo_control.ros.executor import DeadlineLoop, PiezoNode, StopFlag
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.lockstep import LockstepLoop
from piezo_control.ros.messages import read_raw, stream_depth
from piezo_control.ros.parameters import ParameterBinding
from piezo_sim.presets import PRESETS, Preset, get_preset
from piezo_sim.stage import Stage

CONTROLLER_POLL = 0.01  # [s] while the plant waits for a controller

PLANT_PARAMS = spec_table([
    ParamSpec("preset", "px300", "", "plant model", choices=tuple(sorted(PRESETS)),
              read_only=True),
    ParamSpec("rate", 1000.0, "Hz", "sample rate of the simulation and of displacement",
              1.0, 1e5, read_only=True),
    ParamSpec("load_force", 0.0, "N", "external load F_L of eq. (5)", -50.0, 50.0),
    ParamSpec("signal_chain", True, "",
              "simulate D/A, amplifier, sensor and A/D; false: command = actuator volts",
              read_only=True),
    ParamSpec("sensor_noise", 0.0, "V", "white sensor noise, standard deviation", 0.0, 5.0,
              read_only=True),
    ParamSpec("seed", 0, "", "seed of the sensor noise (taken at start and at each reset)",
              0, 2**31 - 1),
    ParamSpec("wait_for_controller", True, "",
              "realtime: start sampling once a voltage_command has arrived (a waiting controller"
              " repeats its safe output); a plant (re)started into a running loop would otherwise"
              " let the controller wind up against a stage its commands do not reach yet",
              read_only=True),
    ParamSpec("command_timeout", 0.1, "s",
              "watchdog: no voltage_command for this long and the stage gets 0 V (WARN)",
              1e-3, 60.0, read_only=True),
    ParamSpec("clock_mode", "realtime", "",
              "realtime: sample on the wall clock; lockstep: publish /clock, step on each command",
              choices=("realtime", "lockstep"), read_only=True),
    ParamSpec("lockstep_timeout", 1.0, "s",
              "lockstep: longest wait for a command before stepping with the held one (counted)",
              1e-3, 3600.0, read_only=True),
    ParamSpec("lockstep_start", "on_peers", "",
              "lockstep: on_peers: one episode once the peers are matched; on_request: one per"
              " ~/run_episode call, the stage reset and sim time from 0 each time",
              choices=("on_peers", "on_request"), read_only=True),
    ParamSpec("lockstep_duration", 0.0, "s",
              "lockstep: sim time of an episode (read at its start); on_peers: the node exits"
              " after it, 0: no end",
              0.0, 1e6),
    ParamSpec("lockstep_subscribers", 1, "",
              "lockstep: displacement subscriptions (controller, recorders) to wait for first",
              1, 100, read_only=True),
    ParamSpec("load_schedule", "", "",
              "load steps 'TIME:FORCE ...' [s:N] on the plant's sample time; overrides load_force"
              " from each TIME on (taken at start and at each reset)"),
    ParamSpec("timing_output", "", "",
              "benchmarks: write sample and command arrival times to this .npz at exit",
              read_only=True),
])


def parse_load_schedule(text: str) -> list[tuple[float, float]]:
    """'0.5:10 1.5:0' -> [(0.5, 10.0), (1.5, 0.0)], the Scenario.load_steps form, time ordered."""
    try:
        steps = [(float(t), float(f)) for t, f in (item.split(":") for item in text.split())]
    except ValueError:
        raise ValueError(f"load_schedule must be 'TIME:FORCE ...', got {text!r}") from None
    if any(b[0] < a[0] for a, b in zip(steps, steps[1:])) or not all(
            math.isfinite(v) for step in steps for v in step):
        raise ValueError(f"load_schedule times must be finite and ordered, got {text!r}")
    return steps


def build_preset(values: dict[str, Value]) -> Preset:
    preset = get_preset(str(values["preset"]))
    if not values["signal_chain"]:
        preset = preset.without_chain()
    if float(values["sensor_noise"]) > 0.0:
        preset = preset.with_sensor_noise(float(values["sensor_noise"]))
    return preset


class PlantNode(PiezoNode):
    def __init__(self) -> None:
        super().__init__("plant")
        self.params = ParameterBinding(self, PLANT_PARAMS, self._apply)
        values = self.params.values
        self.preset = build_preset(values)
        self.period = 1.0 / float(values["rate"])
        self.input = safety.CommandInput(float(values["command_timeout"]))
        self._restart()
        self.publisher = self.create_publisher(JointState, "displacement",
                                              stream_depth(self))
        self.displacement_writer = cdr.JointStateWriter([JOINT], frame_id=JOINT)
        self.command_subscription = self.create_subscription(
            Float64, "voltage_command", self._on_command, 10, raw=True)
        self.create_service(Trigger, "~/reset", self._on_reset)
        self.diagnostics = DiagnosticsPublisher(self, self._report, JOINT)
        if values["clock_mode"] == "lockstep":
            on_request = values["lockstep_start"] == "on_request"
            self.loop = LockstepLoop(
                self, float(values["rate"]), self._tick, lambda: self.input.fresh,
                self._peers_ready, float(values["lockstep_timeout"]),
                self._episode_samples(), on_request)
            if on_request:
                self.create_service(Trigger, "~/run_episode", self._on_run_episode)
        else:
            self.loop = DeadlineLoop(self, float(values["rate"]), self._tick)
        self.probe = TimingProbe(str(values["timing_output"])) if values["timing_output"] else None
        if self.probe is not None:
            self.loop.tick = self.probe.wrap(self.loop.tick)

    def run(self, executor: Executor, stop: StopFlag) -> None:
        if (isinstance(self.loop, DeadlineLoop)
                and self.params.values["wait_for_controller"]):
            self.get_logger().info("waiting for the first voltage_command")
            while not stop and not self.input.fresh:
                executor.spin_once(timeout_sec=CONTROLLER_POLL)
        super().run(executor, stop)

    def _report(self) -> safety.Report:
        """The command input's health, and in real time the ticks the loop skipped: it fell more
        than DeadlineLoop.max_lag periods behind (the process got no CPU for that long)."""
        report = self.input.report()
        if not isinstance(self.loop, DeadlineLoop):
            return report
        return replace(report, values={**report.values, "skipped_ticks": str(self.loop.skipped)})

    def _peers_ready(self) -> bool:
        return (self.publisher.get_subscription_count()
                >= int(self.params.values["lockstep_subscribers"])
                and self.command_subscription.get_publisher_count() > 0)

    def _apply(self, changes: dict[str, Value]) -> None:
        if "load_schedule" in changes:
            parse_load_schedule(str(changes["load_schedule"]))  # refused here if malformed
        if "load_force" in changes:
            self.stage.load_force = float(changes["load_force"])

    def _restart(self) -> None:
        """The stage at rest at 0 V with a fresh noise sequence, the load schedule from its
        start, counters cleared: the state a new run starts from."""
        values = self.params.values
        self.stage = Stage(self.preset, seed=int(values["seed"]))
        self.stage.load_force = float(values["load_force"])
        self.load_schedule = parse_load_schedule(str(values["load_schedule"]))
        self.next_load = 0  # index of the first load step not applied yet
        self.input.reset()
        self.samples = 0

    def _episode_samples(self) -> int:
        return round(float(self.params.values["lockstep_duration"])
                     * float(self.params.values["rate"]))

    def _on_command(self, data: bytes) -> None:
        now = time.monotonic()
        try:
            self.input.receive(read_raw(data, cdr.parse_float64, Float64), now)
        except cdr.CdrError:
            self.input.malformed()
        if self.probe is not None:
            self.probe.arrived(now)

    def _on_reset(self, request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        if isinstance(self.loop, LockstepLoop) and self.loop.running:
            response.message = "refused: a lockstep episode is running"
            return response
        self._restart()
        response.success = True
        response.message = "stage at rest at 0 V, counters cleared"
        return response

    def _on_run_episode(self, request: Trigger.Request,
                        response: Trigger.Response) -> Trigger.Response:
        samples = self._episode_samples()
        if samples <= 0:
            response.message = "refused: lockstep_duration is 0"
            return response
        try:
            self.loop.request(samples)
        except RuntimeError as error:
            response.message = f"refused: {error}"
            return response
        self._restart()
        response.success = True
        response.message = f"episode {self.loop.episodes + 1}: {samples} samples from sim time 0"
        return response

    def _tick(self, k: int, stamp_ns: int) -> None:
        if k > 0:
            self.stage.step(self.input.take(time.monotonic()), self.period)
        # The load of [t_k, t_k+1), set at t_k as the offline core does (simulation.load_at).
        while (self.next_load < len(self.load_schedule)
               and k * self.period >= self.load_schedule[self.next_load][0] - 1e-12):
            self.stage.load_force = self.load_schedule[self.next_load][1]
            self.next_load += 1
        self.publisher.publish(self.displacement_writer.pack(stamp_ns,
                                                             (self.stage.measure(),)))
        self.samples += 1


def main(args: list[str] | None = None) -> int:
    return run_nodes((PlantNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
