"""The plant node's parameters: its typed configuration and table (the stage preset, its
perturbation, rate, clock mode, load schedule, command input).
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from enum import StrEnum

from piezo_control.params import interface
from piezo_control.params.config import Config, parameter, table
from piezo_control.plant.axes import MULTI_AXIS_PRESETS, MultiAxisPreset, is_multi_axis
from piezo_control.plant.load_schedule import parse_load_schedule
from piezo_control.plant.presets import PRESETS, Preset, get_preset, perturbations, perturbed_by
from piezo_control.plant.random_stages import draw_stage


class ClockMode(StrEnum):
    """How the plant samples: ``clock_mode``."""

    REALTIME = "realtime"  # sample on the wall clock
    LOCKSTEP = "lockstep"  # publish /clock, step on each command (piezo_control.ros.lockstep)


class LockstepStart(StrEnum):
    """When a lockstep episode starts: ``lockstep_start``."""

    ON_PEERS = "on_peers"  # one episode once the peers are matched
    ON_REQUEST = "on_request"  # one per ~/run_episode call


@dataclass(frozen=True)
class PlantConfig(Config):
    """The plant node's configuration: one field a parameter (its unit, range and description
    in :data:`PLANT_PARAMS`, listed in docs/interface.md); built by :meth:`Config.of`.

    Attributes
    ----------
    load_steps : list of (float, float)
        ``load_schedule`` parsed: (time [s], force [N]) steps, time ordered.

    Raises
    ------
    ValueError
        A malformed load schedule or perturbation, or a ``command_grace`` of half the period
        or more.
    """

    preset: str = parameter("px300", "", "stage model (piezo_control.plant.presets; of several"
                            " axes: piezo_control.plant.axes, its axes named by joints)",
                            choices=(*sorted(PRESETS), *sorted(MULTI_AXIS_PRESETS)),
                            read_only=True)
    stage_seed: int = parameter(
        -1, "", "a stage drawn from the model family by this seed instead of preset"
        " (piezo_control.plant.random_stages: one stage a seed, for trying piezo tune on stages"
        " no one tuned), its own sensor noise unless sensor_noise is set; -1: the preset",
        -1, 2**31 - 1, read_only=True)
    perturbation: str = parameter(
        "", "", "the preset's quantities scaled, '<quantity><+|-><percent>' space-separated, e.g."
        " 'mass+20 gain-20'; quantities mass, gain, hysteresis, stiffness; empty: none",
        read_only=True)
    joint: str = parameter(interface.JOINT, "", "the joint displacement names", read_only=True)
    joints: list = parameter(
        ["x", "y"], "", "a preset of several axes: their joint names in order, one displacement"
        " of all, one voltage_commands entry each (std_msgs/Float64MultiArray); else unread",
        read_only=True)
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
        if is_multi_axis(self.preset):
            if self.stage_seed >= 0:
                raise ValueError(f"stage_seed draws a stage of one axis: preset {self.preset}"
                                 " has several")
            self._check_axes()
        if not self.command_grace < 0.5 / self.rate:
            raise ValueError(f"command_grace must be below half the period ({0.5 / self.rate:g}"
                             f" s), got {self.command_grace:g}")

    def _check_axes(self) -> None:
        """A preset of several axes runs on the wall clock, one joint name an axis, unloaded and
        unperturbed: ValueError says what else was asked."""
        axes = len(MULTI_AXIS_PRESETS[self.preset].axes)
        if len(self.joints) != axes or len(set(self.joints)) != axes or not all(self.joints):
            raise ValueError(f"preset {self.preset} needs {axes} distinct joint names, got"
                             f" joints {list(self.joints)}")
        if self.clock_mode is not ClockMode.REALTIME:
            raise ValueError(f"preset {self.preset} runs with clock_mode realtime only")
        if self.perturbation or self.load_force or self.load_schedule:
            raise ValueError(f"preset {self.preset} takes no perturbation, load_force or"
                             " load_schedule")

    @property
    def multi_axis(self) -> bool:
        """Whether ``preset`` is a stage of several axes (piezo_control.plant.axes)."""
        return is_multi_axis(self.preset)

    def axes_model(self) -> MultiAxisPreset:
        """The stage of several axes: ``preset``, each axis without its signal chain or with
        sensor noise as ``signal_chain`` and ``sensor_noise`` say."""
        preset = MULTI_AXIS_PRESETS[self.preset]
        axes = tuple(axis if self.signal_chain else axis.without_chain() for axis in preset.axes)
        if self.sensor_noise > 0.0:
            axes = tuple(axis.with_sensor_noise(self.sensor_noise) for axis in axes)
        return replace(preset, axes=axes)

    @property
    def period(self) -> float:
        """The sample period 1 / rate [s]."""
        return 1.0 / self.rate

    @property
    def episode_samples(self) -> int:
        """The samples of one lockstep episode of ``lockstep_duration``."""
        return round(self.lockstep_duration * self.rate)

    def model(self) -> Preset:
        """The stage model: the preset, without its signal chain or with sensor noise.

        Returns
        -------
        Preset
            ``preset`` with ``perturbation``, ``signal_chain`` and ``sensor_noise`` applied.
        """
        if self.stage_seed >= 0:
            preset = perturbed_by(draw_stage(self.stage_seed), self.perturbation)
        else:
            preset = get_preset(self.preset, self.perturbation)
        if not self.signal_chain:
            preset = preset.without_chain()
        if self.sensor_noise > 0.0:
            preset = preset.with_sensor_noise(self.sensor_noise)
        return preset


PLANT_PARAMS = table(PlantConfig)
