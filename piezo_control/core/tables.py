"""Every node's parameters: the ParamSpec tables the nodes declare, the docs list
(tools/param_tables.py) and the core validates with, and the typed configurations of the plant,
the reference generator, the recorder and the excitation. The controller's configuration is
composed of its laws' (piezo_control.core.controller).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from enum import StrEnum

from piezo_control.core import excitation, interface
from piezo_control.core.controller import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.core.load_schedule import parse_load_schedule
from piezo_control.core.parameters import Config, ParamSpec, parameter, table
from piezo_control.core.waveforms import (
    BAND_WAVEFORMS,
    DEFAULT_EDGE_TIME,
    WAVEFORMS,
    Waveform,
)
from piezo_sim.presets import PRESETS, Preset, get_preset, perturbations


class ClockMode(StrEnum):
    REALTIME = "realtime"  # sample on the wall clock
    LOCKSTEP = "lockstep"  # publish /clock, step on each command (piezo_control.ros.lockstep)


class LockstepStart(StrEnum):
    ON_PEERS = "on_peers"  # one episode once the peers are matched
    ON_REQUEST = "on_request"  # one per ~/run_episode call


@dataclass(frozen=True)
class PlantConfig(Config):
    preset: str = parameter("px300", "", "stage model (piezo_sim.presets)",
                            choices=tuple(sorted(PRESETS)), read_only=True)
    perturbation: str = parameter(
        "", "", "the preset's quantities scaled, '<quantity><+|-><percent>' space-separated, e.g."
        " 'mass+20 gain-20'; quantities mass, gain, hysteresis, stiffness; empty: none",
        read_only=True)
    joint: str = parameter(interface.JOINT, "", "the joint displacement names", read_only=True)
    rate: float = parameter(1000.0, "Hz", "sample rate of the simulation and of displacement",
                            1.0, 1e5, read_only=True)
    load_force: float = parameter(0.0, "N", "external load F_L of eq. (5)", -50.0, 50.0)
    signal_chain: bool = parameter(
        True, "", "simulate D/A, amplifier, sensor and A/D; false: command = actuator volts",
        read_only=True)
    sensor_noise: float = parameter(0.0, "V", "white sensor noise, standard deviation", 0.0,
                                    5.0, read_only=True)
    seed: int = parameter(0, "", "seed of the sensor noise (taken at start and at each reset)",
                          0, 2**31 - 1)
    wait_for_controller: bool = parameter(
        True, "", "realtime: start sampling once a voltage_command has arrived (a waiting"
        " controller repeats its safe output); a plant (re)started into a running loop would"
        " otherwise let the controller wind up against a stage its commands do not reach yet",
        read_only=True)
    command_timeout: float = parameter(
        0.1, "s", "watchdog: no voltage_command for this long and the stage gets 0 V (WARN)",
        1e-3, 60.0, read_only=True)
    # Scheduling jitter of a loaded machine delays a command past the next deadline now and
    # then; waiting a little for it keeps the loop's one sample of delay instead of stepping
    # on the previous command (a stale step), while the next deadline stays where it is. A
    # plant itself held off the CPU catches up waiting for each answer, as its stage would not
    # have stalled.
    command_grace: float = parameter(
        0.45e-3, "s", "realtime: how long past a deadline (or past its wake-up, woken late) the"
        " plant waits for the command of the previous sample before it steps without it (stale);"
        " catching up more than a period behind, a period while the commands come; 0: never"
        " waits", 0.0, 1.0,
        read_only=True)
    clock_mode: ClockMode = parameter(
        ClockMode.REALTIME, "",
        "realtime: sample on the wall clock; lockstep: publish /clock, step on each command",
        read_only=True)
    lockstep_timeout: float = parameter(
        1.0, "s", "lockstep: longest wait for a command before stepping with the held one"
        " (counted)", 1e-3, 3600.0, read_only=True)
    lockstep_start: LockstepStart = parameter(
        LockstepStart.ON_PEERS, "", "lockstep: on_peers: one episode once the peers are matched;"
        " on_request: one per ~/run_episode call, the stage reset and sim time from 0 each time",
        read_only=True)
    lockstep_duration: float = parameter(
        0.0, "s", "lockstep: sim time of an episode (read at its start); on_peers: the node exits"
        " after it, 0: no end", 0.0, 1e6)
    lockstep_subscribers: int = parameter(
        1, "", "lockstep: displacement subscriptions (controller, recorders) to wait for first",
        1, 100, read_only=True)
    load_schedule: str = parameter(
        "", "", "load steps 'TIME:FORCE ...' [s:N] on the plant's sample time; overrides"
        " load_force from each TIME on (taken at start and at each reset)")
    timing_output: str = parameter(
        "", "", "benchmarks: write sample and command arrival times to this .npz at exit",
        read_only=True)
    load_steps: list[tuple[float, float]] = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # the dataclass is frozen; a malformed schedule or perturbation is refused here
        object.__setattr__(self, "load_steps", parse_load_schedule(self.load_schedule))
        perturbations(self.perturbation)
        if not self.command_grace < 0.5 / self.rate:
            raise ValueError(f"command_grace must be below half the period ({0.5 / self.rate:g}"
                             f" s), got {self.command_grace:g}")

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    @property
    def episode_samples(self) -> int:
        """The samples of one lockstep episode of ``lockstep_duration``."""
        return round(self.lockstep_duration * self.rate)

    def model(self) -> Preset:
        """The stage model: the preset, without its signal chain or with sensor noise."""
        preset = get_preset(self.preset, self.perturbation)
        if not self.signal_chain:
            preset = preset.without_chain()
        if self.sensor_noise > 0.0:
            preset = preset.with_sensor_noise(self.sensor_noise)
        return preset


@dataclass(frozen=True)
class ReferenceConfig(Config):
    joint: str = parameter(interface.JOINT, "", "the joint reference names", read_only=True)
    waveform: str = parameter("sine", "", "reference shape", choices=WAVEFORMS)
    # By default a reference that moves: 10 um at 1 Hz, well inside any preset's stroke.
    amplitude: float = parameter(10e-6, "m", "half the peak-to-peak excursion", -1.0, 1.0)
    offset: float = parameter(0.0, "m", "centre of the excursion, from the sensor's zero", -1.0,
                              1.0)
    frequency: float = parameter(1.0, "Hz", "repetition frequency", 0.0, 1e4)
    edge_time: float = parameter(DEFAULT_EDGE_TIME, "s", "duration of a smoothed square edge"
                                 " or corner, of a sweep's, multisine's or noise's fade", 0.0,
                                 10.0)
    frequency_end: float = parameter(
        100.0, "Hz", "sweep, multisine, noise: the highest frequency f1 (frequency is f0)", 0.0,
        1e4)
    sweep_time: float = parameter(10.0, "s", "sweep: duration of one log chirp f0..f1, repeated",
                                  0.0, 1e5)
    seed: int = parameter(0, "", "noise: seed of its random phases", 0, 2**31 - 1)
    rate: float = parameter(
        1000.0, "Hz", "references per second, each at its instant (the controller interpolates"
        " them around each sample); under sim time every /clock tick is answered", 1.0, 1e5,
        read_only=True)
    # A few periods ahead: a controller in another process then has the references on both
    # sides of each sample however late a reference's wake-up or delivery is.
    preview: float = parameter(
        0.005, "s", "real time: each reference is published this long before its instant, so"
        " that the controller interpolates it to each sample (0: at its instant)", 0.0, 1.0,
        read_only=True)
    # Fewer wake-ups of the generator, not fewer references: each still has its own message.
    publish_period: float = parameter(
        0.0, "s", "real time: the generator wakes about this often (in whole references of"
        " 1/rate, at least one, at most preview's) and publishes every reference due by then,"
        " each one point at its own instant; 0: at each reference", 0.0, 1.0, read_only=True)
    wave: Waveform = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        # Checks combinations one value cannot, e.g. edge_time against half the period.
        # The band's parameters go only to the shapes that read them, so a sine is one Waveform
        # whatever they are.
        band = ((self.frequency_end, self.sweep_time, self.seed)
                if self.waveform in BAND_WAVEFORMS else ())
        object.__setattr__(self, "wave", Waveform(self.waveform, self.amplitude, self.offset,
                                                  self.frequency, self.edge_time, *band))

    @property
    def period(self) -> float:
        return 1.0 / self.rate

    @property
    def preview_samples(self) -> int:
        return round(self.preview * self.rate)

    @property
    def publish_samples(self) -> int:
        """References per wake-up of the generator: each goes out before its instant."""
        return max(1, min(round(self.publish_period * self.rate), self.preview_samples))


@dataclass(frozen=True)
class RecorderConfig(Config):
    output: str = parameter(
        "", "", "bag directory; empty: recording_<YYYY_MM_DD-HH_MM_SS>; a new value closes the"
        " current bag and records on in the new one")
    topics: list[str] = parameter(list(interface.LOOP_TOPICS), "",
                                  "topics to record; relative names resolve in the node's"
                                  " namespace", read_only=True)
    qos_depth: int = parameter(1000, "", "history depth of each subscription (messages)", 1,
                               100000, read_only=True)


@dataclass(frozen=True)
class ExcitationConfig(Config):
    joint: str = parameter(interface.JOINT, "", "the joint whose displacement samples it answers",
                           read_only=True)
    rate: float = parameter(1000.0, "Hz", "the plant's sample rate: the program has a command a"
                            " sample", 1.0, 1e5, read_only=True)
    amplitude: float = parameter(
        excitation.DEFAULT_AMPLITUDE, "V", "the program's largest command (its first sine);"
        " every section scales with it", 0.01, 10.0, read_only=True)
    subscribers: int = parameter(
        2, "", "voltage_command subscriptions (the plant's, a recorder's) to wait for: until"
        " then it holds 0 V and the program does not start, so a recorder has all of it", 1, 100,
        read_only=True)

    @property
    def period(self) -> float:
        return 1.0 / self.rate


PLANT_PARAMS = table(PlantConfig)
REFERENCE_PARAMS = table(ReferenceConfig)
RECORDER_PARAMS = table(RecorderConfig)
EXCITATION_PARAMS = table(ExcitationConfig)

# Each node's table, in the order the docs list them.
NODE_PARAMS: dict[str, dict[str, ParamSpec]] = {
    "plant": PLANT_PARAMS, "reference_generator": REFERENCE_PARAMS,
    "controller": CONTROLLER_PARAMS, "recorder": RECORDER_PARAMS,
    "excitation": EXCITATION_PARAMS,
}

__all__ = ["CONTROLLER_PARAMS", "ControllerConfig", "PlantConfig", "ReferenceConfig",
           "RecorderConfig", "ClockMode", "LockstepStart", "PLANT_PARAMS", "REFERENCE_PARAMS",
           "RECORDER_PARAMS", "ExcitationConfig", "EXCITATION_PARAMS", "NODE_PARAMS"]
