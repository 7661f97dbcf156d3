"""The plant node's decisions for a stage of several axes (a ``preset`` of
piezo_control.plant.axes), without ROS: the coupled stage and one command input an axis.

As :class:`~.runtime.PlantRuntime` does for one axis: a tick at t_k = k T advances the stage over
[t_k-1, t_k] under the commands held (each axis's :class:`~piezo_control.safety.CommandInput`:
its latest finite command, 0 V once none came for ``command_timeout``) and gives the sensors'
readings. The commands come together, one message of one entry an axis (voltage_commands);
inactive, the stage holds 0 V. So do the controller's forecasts (eq. (P1)): one message naming
every joint, each point a command a joint; a step whose commands are late takes, on each axis,
the one predicted for it.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Sequence
from dataclasses import replace
from functools import cache
from typing import Any

import numpy as np

from piezo_control.plant.axes import MultiAxisStage
from piezo_control.plant.config import PlantConfig
from piezo_control.safety.command_input import CommandInput, Contents
from piezo_control.safety.diagnostics import OK, Log, Report
from piezo_control.safety.publishers import PublisherWatch


class MultiAxisPlantRuntime:
    """The coupled stage and its inputs for one plant node of several joints.

    Parameters
    ----------
    config : PlantConfig
        The plant's configuration, of a multi-axis preset.
    log : callable (level, message) or None, optional
        Where the node's log lines go; None: nowhere.
    active : bool, optional
        Whether the stage follows the commands; False: it holds 0 V.
    """

    def __init__(self, config: PlantConfig, log: Log | None = None, active: bool = True) -> None:
        if not config.multi_axis:
            raise ValueError(f"preset {config.preset} has one axis: PlantRuntime runs it")
        self.config = config
        self.active = active
        self.log: Log = (lambda level, message: None) if log is None else log
        self.period = config.period
        self.model = config.axes_model()
        self.joints = tuple(config.joints)
        self.inputs = [CommandInput(config.command_timeout, joint, config.period)
                       for joint in self.joints]
        self.publishers = PublisherWatch(self.log)
        self.restart()

    def sampling(self) -> str:
        """What the node says as sampling starts."""
        config = self.config
        return (f"sampling {config.preset} ({', '.join(self.joints)}) at {config.rate:g} Hz;"
                f" no voltage_commands for {config.command_timeout:g} s and an axis gets 0 V")

    def activate(self) -> None:
        """The stage follows the commands again, 0 V until the first come."""
        self.active = True
        for command_input in self.inputs:
            command_input.reset()
        self.log(logging.INFO, "active: the stage follows voltage_commands")

    def deactivate(self) -> None:
        """A safe stop: the stage holds 0 V, commands are ignored, nothing is published."""
        self.active = False
        self.log(logging.INFO, "inactive: the stage holds 0 V, voltage_commands is ignored")

    def configure(self, changes: dict[str, Any]) -> None:
        """One parameter set, all or nothing (ValueError says why it is refused)."""
        self.config = self.config.with_changes(changes)

    def restart(self) -> None:
        """The stage at rest at 0 V with fresh noise sequences, the inputs cleared."""
        self.stage = MultiAxisStage(self.model, seed=self.config.seed)
        self.applied = (0.0,) * len(self.joints)  # [V] held over the latest step
        for command_input in self.inputs:
            command_input.reset()

    @property
    def fresh(self) -> bool:
        """Commands came since the last tick."""
        return all(command_input.fresh for command_input in self.inputs)

    @property
    def ready_to_step(self) -> bool:
        """The latest sample's commands came, or none for longer than the timeout, or
        inactive."""
        return not self.active or all(command_input.answered or command_input.watchdog.expired
                                      for command_input in self.inputs)

    def on_commands(self, values: Sequence[float], now: float) -> None:
        """A voltage_commands message arrived: one command [V] an axis, in ``joints`` order;
        one of another length is dropped (counted), a non-finite entry too (on its axis).

        Parameters
        ----------
        values : sequence of float
            The commands [V].
        now : float
            Its arrival on the monotonic clock [s].
        """
        if not self.active:
            return
        if len(values) != len(self.inputs):
            self.malformed_command()
            return
        expired = any(command_input.watchdog.expired for command_input in self.inputs)
        for command_input, value in zip(self.inputs, values):
            command_input.receive(float(value), now)
        if expired and not any(command_input.watchdog.expired for command_input in self.inputs):
            self.log(logging.INFO, "voltage_commands back: the stage follows them again")

    def malformed_command(self) -> None:
        """A message no Float64MultiArray of one entry an axis: dropped on every axis."""
        for command_input in self.inputs:
            command_input.malformed()

    def on_forecast(self, stamp_ns: int, contents: Callable[[], Contents]) -> None:
        """A voltage_command_forecast (eq. (P1)) of the sample stamped ``stamp_ns``, naming
        every joint in ``joints`` order, each point's commands one a joint: each axis's input
        keeps its joint's (read once, when a late command first needs them); refused on every
        axis (counted) if no sample of that stamp was published yet, as for one axis.

        Parameters
        ----------
        stamp_ns : int
            The stamp of the sample the forecast follows [ns].
        contents : callable () -> Contents
            Reads the joint names, offsets [ns] and commands [V] (point-major) when needed.
        """
        if stamp_ns > self.inputs[0].sample_ns:
            self.malformed_forecast()
            return
        read = cache(contents)
        for i, command_input in enumerate(self.inputs):
            command_input.forecast.receive(stamp_ns, lambda i=i: self._joint_forecast(read(), i))

    def _joint_forecast(self, contents: Contents, axis: int) -> Contents:
        """Joint ``axis``'s part of a forecast of every joint; ValueError for another one."""
        names, offsets, commands = contents
        n = len(self.joints)
        if tuple(names) != self.joints or len(commands) != n * len(offsets):
            raise ValueError(f"a forecast of {', '.join(names)} with {len(commands)} commands"
                             f" for {len(offsets)} points")
        return [self.joints[axis]], offsets, commands[axis::n]

    def malformed_forecast(self) -> None:
        """Bytes whose header no parser reads: counted with each axis's forecasts refused."""
        for command_input in self.inputs:
            command_input.forecast.refuse()

    def tick(self, k: int, now: float, stamp_ns: int) -> tuple[float, ...] | None:
        """Sample k: advance the stage to t_k under the held commands (from k = 1; 0 V while
        inactive); the sensors' readings [m] from their zeros, None while inactive."""
        if k > 0:
            trips = sum(command_input.watchdog.trips for command_input in self.inputs)
            commands = (tuple(command_input.take(now) for command_input in self.inputs)
                        if self.active else (0.0,) * len(self.inputs))
            self.applied = commands
            self.stage.step(np.array(commands), self.period)
            if sum(command_input.watchdog.trips for command_input in self.inputs) > trips:
                self.log(logging.WARNING, f"no voltage_commands for over"
                         f" {self.config.command_timeout:g} s: an axis gets 0 V")
        if not self.active:
            return None
        for command_input in self.inputs:
            command_input.sampled(stamp_ns)
        return tuple(float(reading) for reading in self.stage.measure())

    def report(self) -> Report:
        """The worst of the axes' command inputs' reports, each axis's values by joint, with
        the count of voltage_commands' publishers (ERROR while more than one)."""
        reports = [command_input.report() for command_input in self.inputs]
        worst = max(range(len(reports)), key=lambda i: reports[i].level)
        values = {f"{joint}.{key}": value for joint, report in zip(self.joints, reports)
                  for key, value in report.values.items()}
        report = Report(reports[worst].level, f"{self.joints[worst]}: {reports[worst].message}",
                        {**values, **self.publishers.values()})
        if not self.active:
            report = replace(report, level=OK, message="inactive: the stage holds 0 V")
        doubled = self.publishers.report(report)
        return report if doubled is None else doubled
