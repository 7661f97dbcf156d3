"""The plant node's decisions, without ROS: the simulated stage, its command input and watchdog,
and the load schedule. The node converts messages, runs the loop and calls this.

One tick (:meth:`PlantRuntime.tick`) at t_k = k T: from k = 1 the stage first advances over
[t_k-1, t_k] under the command held (:class:`~piezo_control.safety.CommandInput`: the
latest finite command, 0 V once none came for ``command_timeout``); then the load steps due at
t_k apply for [t_k, t_k+1), as the offline loop applies them; the tick gives the sensor reading.
Inactive (a managed node deactivated, :meth:`PlantRuntime.deactivate`) the stage advances under
0 V, commands are ignored and the ticks give nothing to publish.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Mapping
from dataclasses import replace
from typing import Any

from piezo_control.plant.config import PlantConfig
from piezo_control.plant.load_schedule import begun
from piezo_control.plant.stage import Stage
from piezo_control.safety.command_input import CommandInput, Contents
from piezo_control.safety.diagnostics import OK, Log, Report, unlogged
from piezo_control.safety.publishers import PublisherWatch


class PlantRuntime:
    """The stage, its input and its load schedule for one plant node (see the module docstring).

    ``config`` is the plant's configuration; live changes (:meth:`configure`) apply the
    ``load_force`` at once, and ``seed`` and ``load_schedule`` at the next :meth:`restart`.
    Times ``now`` are seconds of the monotonic clock the command watchdog runs on. ``log``
    receives what the node should log: the watchdog's trips and the commands' return, and a
    second publisher of voltage_command (:attr:`publishers`, which the node tells the counts).

    Parameters
    ----------
    config : PlantConfig
        The plant's configuration.
    log : callable (level, message) or None, optional
        Where the node's log lines go; None: nowhere.
    active : bool, optional
        Whether the stage follows the commands (:meth:`activate`); False: it holds 0 V.
    """

    def __init__(self, config: PlantConfig, log: Log | None = None, active: bool = True) -> None:
        self.config = config
        self.active = active
        self.log: Log = unlogged if log is None else log
        self.period = config.period  # [s] rate is read-only
        self.model = config.model()
        self.input = CommandInput(config.command_timeout, config.joint, config.period)
        self.publishers = PublisherWatch(self.log)  # of voltage_command, a look each report
        self.restart()

    @classmethod
    def of(cls, values: Mapping[str, Any] | None = None, log: Log | None = None) -> PlantRuntime:
        """A runtime of parameter values over the defaults (as at launch).

        Parameters
        ----------
        values : mapping of str to value, optional
            Plant parameters by name (SI units).
        log : callable (level, message) or None, optional
            As the constructor's.

        Returns
        -------
        PlantRuntime

        Raises
        ------
        ValueError
            A value refused (PlantConfig.of).
        """
        return cls(PlantConfig.of(values), log)

    def sampling(self) -> str:
        """What the node says as sampling starts."""
        config = self.config
        stage = (config.preset if config.stage_seed < 0
                 else f"{self.model.name} ({self.model.description})")  # the drawn stage's physics
        return (f"sampling {stage} at {config.rate:g} Hz ({config.clock_mode.value});"
                f" no voltage_command for {config.command_timeout:g} s and the stage gets 0 V")

    def activate(self) -> None:
        """The stage follows the commands again, from a command input as at start (0 V until
        the first command comes)."""
        self.active = True
        self.input.reset()
        self.log(logging.INFO, "active: the stage follows voltage_command")

    def deactivate(self) -> None:
        """A safe stop: the stage holds 0 V, commands are ignored, no sample is published;
        parameter sets still apply."""
        self.active = False
        self.log(logging.INFO, "inactive: the stage holds 0 V, voltage_command is ignored")

    def configure(self, changes: Mapping[str, Any]) -> None:
        """One parameter set, all or nothing: ValueError says why it is refused.

        Parameters
        ----------
        changes : mapping of str to value
            The plant parameters asked for, by name.

        Raises
        ------
        ValueError
            A value refused, or a read-only parameter given.
        """
        self.config = self.config.with_changes(changes)
        if "load_force" in changes:
            self.stage.load_force = self.config.load_force

    def restart(self) -> None:
        """The stage at rest at 0 V with a fresh noise sequence, the load schedule from its
        start, counters cleared: the state a new run starts from."""
        self.stage = Stage(self.model, seed=self.config.seed)
        self.stage.load_force = self.config.load_force
        self.load_steps = self.config.load_steps
        self.next_load = 0  # index of the first load step not applied yet
        self.applied = 0.0  # [V] the command the stage held over the latest step
        self.input.reset()

    @property
    def fresh(self) -> bool:
        """A command came since the last tick."""
        return self.input.fresh

    @property
    def ready_to_step(self) -> bool:
        """Nothing to wait for at a deadline: the latest sample's command came, or none has
        come for longer than the watchdog's timeout (the stage gets 0 V; no controller is
        answering), or inactive."""
        return not self.active or self.input.answered or self.input.watchdog.expired

    def on_command(self, value: float, now: float) -> None:
        """A voltage_command arrived.

        Parameters
        ----------
        value : float
            The command [V]; a non-finite one is dropped (counted).
        now : float
            Its arrival on the monotonic clock [s].
        """
        if not self.active:
            return
        expired = self.input.watchdog.expired
        self.input.receive(value, now)
        if expired and not self.input.watchdog.expired:
            self.log(logging.INFO, "voltage_command back: the stage follows it again")

    def malformed_command(self) -> None:
        """Bytes no Float64 parser reads: dropped, like a NaN."""
        self.input.malformed()

    def on_forecast(self, stamp_ns: int, contents: Callable[[], Contents]) -> None:
        """A voltage_command_forecast (eq. (P1)) of the sample stamped ``stamp_ns``; refused
        (counted) if no sample of that stamp was published yet: kept as the newest, a stamp
        from the future would shut out every forecast after it.

        Parameters
        ----------
        stamp_ns : int
            The stamp of the sample the forecast follows [ns].
        contents : callable () -> Contents
            Reads the forecast's joint names, offsets [ns] and commands [V] when one is needed.
        """
        if stamp_ns > self.input.sample_ns:
            self.input.forecast.refuse()
            return
        self.input.forecast.receive(stamp_ns, contents)

    def malformed_forecast(self) -> None:
        """Bytes whose header no parser reads: counted with the forecasts refused."""
        self.input.forecast.refuse()

    def tick(self, k: int, now: float, stamp_ns: int) -> float | None:
        """Sample k, stamped ``stamp_ns``: advance the stage to t_k under the held command (from
        k = 1; 0 V while inactive), apply the load due at t_k; the sensor reading [m].

        Parameters
        ----------
        k : int
            The sample's index from the run's start.
        now : float
            The monotonic clock [s] (the command watchdog's).
        stamp_ns : int
            The sample's stamp [ns].

        Returns
        -------
        float or None
            The displacement as the sensor reads it at t_k [m], from the sensor's zero; None
            while inactive (nothing to publish).
        """
        if not self.active:
            self.applied = 0.0
            if k > 0:
                self.stage.step_and_measure(0.0, self.period)
            self._apply_loads(k)
            return None
        if k > 0:
            trips = self.input.watchdog.trips
            self.applied = self.input.take(now)
            reading = self.stage.step_and_measure(self.applied, self.period)
            if self.input.watchdog.trips > trips:
                self.log(logging.WARNING, f"no voltage_command for over"
                         f" {self.input.timeout:g} s: the stage gets 0 V")
        else:
            reading = self.stage.measure()
        self._apply_loads(k)
        self.input.sampled(stamp_ns)
        return reading

    def _apply_loads(self, k: int) -> None:
        """The load steps due at t_k."""
        # The loads due at t_k act from t_k on: on the next step (the reading does not see
        # the load force).
        t = k * self.period
        while self.next_load < len(self.load_steps) and begun(self.load_steps[self.next_load][0],
                                                               t):
            self.stage.load_force = self.load_steps[self.next_load][1]
            self.next_load += 1

    def report(self) -> Report:
        """The plant's diagnostics: its command input's (CommandInput.report), with the count of
        voltage_command's publishers at the node's last look; ERROR while it is more than one
        (a second controller drives the stage). Inactive, its message says so."""
        report = self.input.report()
        report = replace(report, values={**report.values, **self.publishers.values()})
        if not self.active:
            report = replace(report, level=OK, message="inactive: the stage holds 0 V")
        doubled = self.publishers.report(report)
        return report if doubled is None else doubled
