"""reference_generator: publishes the reference xm, xm', xm'' at a fixed rate.

``reference`` is trajectory_msgs/JointTrajectory with one point for joint 'stage'. Time runs from
node start and is never restarted, so changing the waveform live keeps the phase continuous.

With ``use_sim_time: true`` (lockstep, see piezo_control.ros.lockstep) it has no loop of its own:
each ``/clock`` t_k is answered with the references up to t_k+REFERENCE_LOOKAHEAD not sent yet,
stamped with their instants and evaluated there, the waveform's time being sim time (as in the
offline core). A /clock that repeats or goes back starts the answers again from there (a new
lockstep episode).
"""

from __future__ import annotations

from rosgraph_msgs.msg import Clock
from trajectory_msgs.msg import JointTrajectory

from piezo_control.bags import cdr
from piezo_control.core.interface import JOINT, STREAM_DEPTH
from piezo_control.core.parameters import ParamSpec, Value, spec_table
from piezo_control.core.waveforms import DEFAULT_EDGE_TIME, WAVEFORMS, Waveform
from piezo_control.ros.executor import DeadlineLoop, PiezoNode
from piezo_control.ros.executor import main as run_nodes
from piezo_control.ros.lockstep import REFERENCE_LOOKAHEAD
from piezo_control.ros.messages import read_raw, stream_depth
from piezo_control.ros.parameters import ParameterBinding

_WAVEFORM_FIELDS = ("amplitude", "offset", "frequency", "edge_time")

REFERENCE_PARAMS = spec_table([
    ParamSpec("waveform", "sine", "", "reference shape", choices=WAVEFORMS),
    ParamSpec("amplitude", 0.0, "m", "half the peak-to-peak excursion", -1.0, 1.0),
    ParamSpec("offset", 0.0, "m", "centre of the excursion, from the sensor's zero", -1.0, 1.0),
    ParamSpec("frequency", 1.0, "Hz", "repetition frequency", 0.0, 1e4),
    ParamSpec("edge_time", DEFAULT_EDGE_TIME, "s", "duration of a smoothed square edge or corner",
              0.0, 10.0),
    # 1 kHz: the controller advances a reference to its sample by its derivatives, and across a
    # 10 ms square edge (jerk up to 3000 m/s^3 at 50 um) 4 ms of that is 32 um wrong, 1 ms 0.5.
    ParamSpec("rate", 1000.0, "Hz",
              "publication rate in real time (the controller advances each reference to its"
              " sample by its derivatives); under sim time every /clock tick is answered",
              1.0, 1e5, read_only=True),
])


def make_waveform(values: dict[str, Value]) -> Waveform:
    """The Waveform of a full parameter set; ValueError if the combination is invalid."""
    return Waveform(str(values["waveform"]), *(float(values[name]) for name in _WAVEFORM_FIELDS))


class ReferenceGeneratorNode(PiezoNode):
    def __init__(self) -> None:
        super().__init__("reference_generator")
        self.params = ParameterBinding(self, REFERENCE_PARAMS, self._apply)
        self.waveform = make_waveform(self.params.values)
        self.period = 1.0 / float(self.params.values["rate"])
        self.publisher = self.create_publisher(JointTrajectory, "reference",
                                              stream_depth(self))
        self.reference_writer = cdr.TrajectoryPointWriter([JOINT])
        if self.get_parameter("use_sim_time").value:
            self.published_k = -1  # the last sample whose reference is out
            self.clock_k = -1  # the sample of the last /clock
            self.create_subscription(Clock, "/clock", self._on_clock, STREAM_DEPTH, raw=True)
            return
        # Each point carries xm, xm' and xm'' of its nominal instant, so wake-up jitter does no
        # harm here: the coarse wait leaves the CPU to the plant and the controller.
        self.loop = DeadlineLoop(self, float(self.params.values["rate"]), self._tick,
                                            precise=False)

    def _on_clock(self, data: bytes) -> None:
        # REFERENCE_LOOKAHEAD samples ahead: the plant sends /clock only every CLOCK_EVERY
        # samples, and the controller needs each sample's reference before the sample.
        now_k = round(read_raw(data, cdr.parse_clock, Clock) * 1e-9 / self.period)
        # A tick again (the plant still waits for sample 0: the first answer may have gone out
        # before the controller's subscription matched) or back (a new episode): answer from it.
        if now_k <= self.clock_k:
            self.published_k = now_k - 1
        self.clock_k = now_k
        for k in range(max(self.published_k + 1, now_k), now_k + REFERENCE_LOOKAHEAD + 1):
            self._tick(k, round(k * self.period * 1e9))
        self.published_k = now_k + REFERENCE_LOOKAHEAD

    def _apply(self, changes: dict[str, Value]) -> None:
        # Checks combinations one value cannot, e.g. edge_time against half the period.
        self.waveform = make_waveform({**self.params.values, **changes})

    def _tick(self, k: int, stamp_ns: int) -> None:
        t = k * self.period
        point = self.waveform.evaluate(t)
        self.publisher.publish(self.reference_writer.pack(
            stamp_ns, (point.position,), (point.velocity,), (point.acceleration,),
            round(t * 1e9)))


def main(args: list[str] | None = None) -> int:
    return run_nodes((ReferenceGeneratorNode,), args)


if __name__ == "__main__":
    raise SystemExit(main())
