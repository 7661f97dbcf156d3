"""The controller node's decisions for a stage of several joints (its ``joints``), without ROS:
one :class:`~.runtime.ControllerRuntime` a joint, each of the same configuration on its own
joint, behind the decoupling of eq. (D1) (:func:`.axes.decoupled`, as the offline loop).

A displacement message naming every joint gives each runtime the decoupled readings D m, a
reference point naming every joint the decoupled references D r (xm, xm', xm'' alike); each
runtime then decides as it does alone (its checks, watchdog, start ramp, learning: its period
the generator's frame with ``learning_period`` 0), and the sample's commands go out together,
a joint whose runtime dropped the sample holding its last. So do the forecasts (eq. (P1)):
every ``forecast_period`` one of every joint, on one schedule (each joint's runtime forecasts
whenever asked), so that none is left out when the joints' runtimes part.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from piezo_control.control.axes import decoupled, decoupling_matrix
from piezo_control.control.config import ControllerConfig
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.forecast import ForecastSchedule
from piezo_control.safety.diagnostics import Log, Report


class MultiJointRuntime:
    """One ControllerRuntime a joint behind D (see the module docstring).

    Parameters
    ----------
    config : ControllerConfig
        With several ``joints``.
    clock, listening, log, active
        As :class:`ControllerRuntime` takes them (real time only: no sim time).
    """

    def __init__(self, config: ControllerConfig, *, clock: Callable[[], float],
                 listening: Callable[[], bool], log: Log, active: bool = True) -> None:
        self.joints = tuple(config.joints)
        self.sim_time = False  # as ControllerRuntime's: real time only
        self.config, self.log = config, log
        self.decoupling = decoupling_matrix(config.coupling, len(self.joints))
        self.runtimes = [ControllerRuntime(self._joint_config(config, joint), sim_time=False,
                                           clock=clock, listening=listening, log=log,
                                           active=active) for joint in self.joints]
        self.forecasts = ForecastSchedule(config.period)  # one schedule for every joint
        self.commands = [runtime.safe_output for runtime in self.runtimes]
        self.states: list[tuple[float, ...] | None] = [None] * len(self.joints)

    @staticmethod
    def _joint_config(config: ControllerConfig, joint: str) -> ControllerConfig:
        """A joint's runtime's: ``config`` on ``joint``, a forecast whenever asked."""
        return replace(config, joint=joint,
                       forecast=replace(config.forecast, forecast_period=0.0))

    def _decoupled(self, names: Sequence[str],
                   rows: Sequence[Sequence[float]]) -> tuple[list[float], ...]:
        """Eq. (D1) on ``rows`` (each a value a name, ordered as ``names``) when every row
        names every joint; else the rows as they are (each runtime's checks say why)."""
        if not set(self.joints) <= set(names) or any(len(row) != len(names) for row in rows):
            return tuple(list(row) for row in rows)
        index = [list(names).index(joint) for joint in self.joints]
        own = decoupled(self.decoupling, np.array([[row[i] for row in rows] for i in index],
                                                  dtype=float))
        out = tuple(list(row) for row in rows)
        for j, i in enumerate(index):
            for r, row in enumerate(out):
                row[i] = float(own[j, r])
        return out

    def on_displacement(self, stamp_ns: int, names: Sequence[str],
                        positions: Sequence[float]) -> tuple[float, ...] | None:
        """A displacement message: the commands [V] to publish, a joint's last where its
        runtime dropped the sample; None when every one did."""
        (readings,) = self._decoupled(names, (positions,))
        outputs = [runtime.on_displacement(stamp_ns, names, readings)
                   for runtime in self.runtimes]
        self.states = [None if output is None else output[2] for output in outputs]
        if all(output is None for output in outputs):
            return None
        for i, output in enumerate(outputs):
            if output is not None:
                self.commands[i] = output[1]
        return tuple(self.commands)

    def forecast(self, stamp_ns: int) -> tuple[list[int], list[float]] | None:
        """Eq. (P1) of every joint after the commands of the sample ``stamp_ns``, if one is due
        (``forecast_period``): each point's time after that sample [ns] and the commands [V],
        point-major (a point's of every joint, in ``joints`` order). None if none is due or a
        joint's runtime gives none (it dropped the sample, or is on its start ramp)."""
        if not self.forecasts.due(self.config.forecast, stamp_ns):
            return None
        joints = []
        for runtime in self.runtimes:
            if (joint := runtime.forecast(stamp_ns)) is None:
                return None
            joints.append(joint[1])
        self.forecasts.last_ns = stamp_ns
        return joint[0], [command for point in zip(*joints) for command in point]

    def on_reference(self, stamp_ns: int, names: Sequence[str],
                     point: Sequence[Sequence[float]]) -> None:
        """A reference message: each runtime its joint's decoupled point."""
        if point:  # an empty velocity or acceleration is 0 (joint_reference)
            point = self._decoupled(names, tuple(row or (0.0,) * len(names) for row in point))
        for runtime in self.runtimes:
            runtime.on_reference(stamp_ns, names, point)

    def on_generator_parameters(self, values: Mapping[str, Any]) -> None:
        """The reference generator's parameters: each joint's learning takes its period from
        them (a scan's frame, :meth:`ControllerRuntime.on_generator_parameters`)."""
        for runtime in self.runtimes:
            runtime.on_generator_parameters(values)

    def malformed_displacement(self) -> None:
        for runtime in self.runtimes:
            runtime.malformed_displacement()

    def malformed_reference(self) -> None:
        for runtime in self.runtimes:
            runtime.malformed_reference()

    def check_watchdog(self) -> tuple[float, ...] | None:
        """The commands to publish now, if any runtime's watchdog says so (its safe output)."""
        holds = [runtime.check_watchdog() for runtime in self.runtimes]
        if all(hold is None for hold in holds):
            return None
        for i, hold in enumerate(holds):
            if hold is not None:
                self.commands[i] = hold
        return tuple(self.commands)

    def configure(self, changes: Mapping[str, Any]) -> None:
        """One parameter set on every joint, all or nothing (the same configuration checks);
        ``forecast_period`` is this runtime's schedule (logged here)."""
        config = self.config.with_changes(changes)  # refused before any applies
        joint_changes = {name: value for name, value in changes.items()
                         if name != "forecast_period"}
        for runtime in self.runtimes:
            runtime.law.config.with_changes(joint_changes)
        before, self.config = self.config.forecast.forecast_period, config
        for runtime in self.runtimes:
            runtime.configure(joint_changes)
        if config.forecast.forecast_period != before:
            self.log(logging.INFO, f"set forecast_period: {before!r} ->"
                     f" {config.forecast.forecast_period!r}")

    def reset(self) -> None:
        for runtime in self.runtimes:
            runtime.reset()

    def activate(self) -> None:
        for runtime in self.runtimes:
            runtime.activate()

    def deactivate(self) -> None:
        for runtime in self.runtimes:
            runtime.deactivate()

    def report(self) -> Report:
        """The worst of the joints' reports, its message named, every joint's values by it."""
        reports = [runtime.report() for runtime in self.runtimes]
        worst = max(range(len(reports)), key=lambda i: reports[i].level)
        values = {f"{joint}.{key}": value for joint, report in zip(self.joints, reports)
                  for key, value in report.values.items()}
        return Report(reports[worst].level, f"{self.joints[worst]}: {reports[worst].message}",
                      values)

    def on_publishers(self, counts: Mapping[str, int]) -> None:
        for runtime in self.runtimes:
            runtime.health.on_publishers(counts)
