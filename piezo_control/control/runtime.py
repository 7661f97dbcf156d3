"""The controller node's decisions, without ROS, as control_toolbox's PidROS wraps its Pid: the
node converts messages and calls this; this owns the law and everything around it.

One sample's path (:meth:`ControllerRuntime.on_displacement`):

1. under sim time (lockstep) a sample whose reference has not come yet waits for it;
2. the checks (:class:`~piezo_control.safety.DisplacementChecks`): a dropped sample is
   counted by reason in ``dropped`` and changes nothing else;
3. the displacement watchdog is fed; while no one subscribes to the commands, or while
   inactive (a managed node deactivated), the output is the safe one and the law waits;
4. the law's reference (:class:`~piezo_control.control.law_reference.LawReference`): the
   generator's at the sample's instant, the stage held until the first comes, joined from the
   stage over ``start_ramp`` after a start or a resume;
5. after an outage (or on activation) the law resumes bumplessly from the safe output;
6. the sample's effort, when the driver gives one, says whether the plant applied the
   commands (:func:`applied`); while it holds 0 V and they are not 0 V (its command watchdog
   after a link cut, its command path not yet back) the loop is open: the law neither integrates nor
   adapts nor learns, and its reference stays at the stage (``start_ramp``), each such sample
   counted in ``open_loop``; once the plant applies the commands again the law goes on from its
   held state, its reference joining the reference from the stage over ``start_ramp``, and the
   learning waits as after an outage;
7. the law's step (:func:`piezo_control.control.step.controller_step`, which owns the output
   path to the clamp): (stamp, command, controller_state values) for the node to publish.

The reference generator's parameters (:meth:`ControllerRuntime.on_generator_parameters`) tell
the learning the reference's period and shape. Every drop passes through ``_drop``, every
event for the log through ``log``.
"""

from __future__ import annotations

import logging
import math
from collections import Counter
from collections.abc import Callable, Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from piezo_control.control.config import ControllerConfig
from piezo_control.control.controller import Controller
from piezo_control.control.law_reference import LawReference
from piezo_control.control.loop_health import LoopHealth
from piezo_control.control.reference_buffer import joint_reference
from piezo_control.params.config import changes_said
from piezo_control.params.forecast import ForecastSchedule
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.references.config import REFERENCE_PARAMS, ReferenceConfig
from piezo_control.references.scan import ScanPattern
from piezo_control.references.waveforms import ReferencePoint, Waveform, extrapolated
from piezo_control.safety.diagnostics import Log, Report, SinceReport, rate_report, unlogged
from piezo_control.safety.displacement import (
    DROP_REASONS,
    MALFORMED,
    WRONG_JOINT,
    DisplacementChecks,
    DropLog,
)
from piezo_control.safety.plant_hold import PlantHold
from piezo_control.safety.watchdog import Watchdog, watched_report

Sample = tuple[int, Sequence[str], Sequence[float], Sequence[float]]  # stamp [ns], name[],
# position[], effort[]
Output = tuple[int, float, tuple[float, ...]]  # stamp [ns], command [V], controller_state values
_ERROR = STATE_FIELDS.index("error")  # xm - x [m]
_COMMAND = STATE_FIELDS.index("command")  # [V]


class ControllerRuntime:
    """Everything the controller node decides (see the module docstring).

    Parameters
    ----------
    config : ControllerConfig
        The configuration; its ``joint`` is the joint whose displacement and reference are
        taken.
    sim_time : bool
        The node runs on sim time (lockstep).
    clock : Callable[[], float]
        The time [s] of the clock the displacement watchdog runs on (the node's clock under
        sim time, where a paused plant stops time; the monotonic clock otherwise).
    listening : Callable[[], bool]
        Whether voltage_command has a subscriber, asked only until it has.
    log : Callable[[int, str], None], optional
        Receives (logging level, message) of what the node should log, once per event.
    active : bool, optional
        Whether the law runs on the samples (:meth:`activate`); False: the output is the safe
        one until it is activated (a managed node configured, not yet activated).

    Attributes
    ----------
    law : Controller
        The controller the samples step.
    health : LoopHealth
        The report period's tracking error and saturation; the node tells it the publishers
        of its topics (:meth:`LoopHealth.on_publishers`).
    """

    def __init__(self, config: ControllerConfig, *, sim_time: bool,
                 clock: Callable[[], float], listening: Callable[[], bool],
                 log: Log = unlogged, active: bool = True) -> None:
        self.law = Controller(config)
        self.active = active
        self.sim_time = sim_time
        self.clock = clock
        self.listening = listening
        self.log = log
        self.health = LoopHealth(config, log)
        self.joint = config.joint  # read-only
        self.period = config.period  # [s] read-only
        # In lockstep the plant's links match first: its commands are heard from the start.
        self.heard = sim_time
        self.generator: dict[str, Any] = {}  # the reference generator's parameters known
        # the generator's waveform or scan, if its parameters are known
        self.waveform: Waveform | ScanPattern | None = None
        self._start()
        self.cannot_act: str | None = None  # why the law outputs 0 V whatever the error
        self._say_whether_it_acts()

    @classmethod
    def of(cls, values: Mapping[str, Any] | None = None, **options: Any) -> ControllerRuntime:
        """A runtime of parameter values over the defaults (as at launch)."""
        return cls(ControllerConfig.of(values), **options)

    def _start(self) -> None:
        """Counters, checks, watchdog and references as at start."""
        config = self.law.config
        self.checks = DisplacementChecks(self.joint, config.period)
        self.watchdog = Watchdog(config.displacement_timeout)
        self.dropped: Counter[str] = Counter(dict.fromkeys(DROP_REASONS, 0))
        self.dropped_reference = 0
        self.drop_log = DropLog()
        self.foreign_reference = False  # said: references name other joints
        self.since_report = SinceReport()
        self.samples = 0  # the samples the law ran on
        self.resuming = False  # the next sample the law runs on resumes from the safe output
        self.target = LawReference(self.sim_time, lambda: self.law.config.start_ramp)
        self.pending: Sample | None = None
        self.hold = PlantHold(lambda level, message: self.log(level, message))
        self.stepped_ns: int | None = None  # the stamp of the last sample the law ran on
        self.forecasts = ForecastSchedule(self.period)

    @property
    def open_loop(self) -> int:
        """The samples the plant's effort said it was not applying the commands."""
        return self.hold.open_samples

    @property
    def config(self) -> ControllerConfig:
        return self.law.config

    @property
    def safe_output(self) -> float:
        return self.law.config.safe_output

    @property
    def holding(self) -> bool:
        """No displacement yet, or none for longer than the timeout: the output is the safe one."""
        return self.watchdog.waiting or self.watchdog.expired

    def activate(self) -> None:
        """The law runs on the samples again, resuming bumplessly from the safe output."""
        self.active = True
        self.log(logging.INFO, "active: the law runs, resuming from the safe output")

    def deactivate(self) -> None:
        """A safe stop: the output is the safe one for every sample and every watchdog check,
        the law and its learning wait; parameter sets still apply."""
        self.active = False
        self.resuming = True
        self.log(logging.INFO, f"inactive: holding {self.safe_output:g} V, the law waits")

    def configure(self, changes: Mapping[str, Any]) -> None:
        """One parameter set, all or nothing: ValueError says why it is refused. What changed
        is logged once (INFO)."""
        before = self.law.config
        self.law.configure(changes)
        if (said := changes_said(before, self.law.config, changes.keys())) is not None:
            self.log(logging.INFO, f"set {said}")
        self._say_whether_it_acts()

    def _say_whether_it_acts(self) -> None:
        """Log once when the configuration leaves the law unable to act, and once when it can
        again."""
        config = self.law.config
        reason = config.law.cannot_act()
        if reason == self.cannot_act:
            return
        if reason is not None:
            self.log(logging.WARNING, f"the controller cannot act: {reason} (set the gains)")
        else:
            self.log(logging.INFO, f"the controller acts again: {config.mode.value} law")
        self.cannot_act = reason

    def on_generator_parameters(self, values: Mapping[str, Any]) -> None:
        """Parameters of the reference generator (all at start, then each change): the
        waveform, or the scan, the learning takes its period (a scan's frame) and shape from
        (``learning_period`` 0)."""
        self.generator.update((k, v) for k, v in values.items()
                              if k in REFERENCE_PARAMS and v is not None)
        try:
            waveform: Waveform | ScanPattern | None = ReferenceConfig.of(self.generator).pattern
        except ValueError:  # not all known yet, or a combination the generator refuses too
            waveform = None
        if waveform != self.waveform:
            self.waveform = waveform
            self.law.follow_reference(waveform)
            if isinstance(waveform, ScanPattern):
                self.log(logging.INFO, f"reference: {waveform.kind} of {waveform.lines} lines at"
                         f" {waveform.rate:g} Hz, a frame of {waveform.frame_period:g} s;"
                         " learning memory cleared")
            elif waveform is not None:
                self.log(logging.INFO, f"reference: {waveform.kind} at {waveform.frequency:g} Hz;"
                         f" learning memory cleared")

    def reset(self) -> None:
        """A new run: integrator, estimates, references and counters as at start."""
        self.law.reset()
        self._start()

    def on_reference(self, stamp_ns: int, names: Sequence[str],
                     point: Sequence[Sequence[float]]) -> Output | None:
        """A reference message's (stamp, joint names, (positions, velocities,
        accelerations)); under sim time the output of the sample it releases, if one waited."""
        reference = joint_reference(names, point, self.joint)
        if reference is None:
            self.dropped_reference += 1
            if self.joint not in names and not self.foreign_reference:
                self.foreign_reference = True
                self.log(logging.WARNING, f"reference dropped: {self._foreign(names)}")
            return None
        self.foreign_reference = False
        self.target.add(stamp_ns, reference)
        if not self.sim_time:
            return None
        if self.pending is None or not self.target.references.ready(self.pending[0]):
            return None
        pending, self.pending = self.pending, None
        return self._sample(*pending)

    def malformed_reference(self) -> None:
        """Bytes no trajectory parser reads: counted with the unusable references."""
        self.dropped_reference += 1

    def on_displacement(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                        efforts: Sequence[float] = ()) -> Output | None:
        """A displacement message.

        Parameters
        ----------
        stamp_ns : int
            Its stamp [ns].
        names : Sequence[str]
            Its joint names.
        positions : Sequence[float]
            Its positions [m].
        efforts : Sequence[float], optional
            Its efforts: the command [V] the plant held over the period before the sample, as
            the positions are ordered; empty: unknown (the loop taken as closed).

        Returns
        -------
        Output or None
            What to publish: (stamp [ns], command [V], controller_state values); None for a
            sample dropped, or waiting for its reference under sim time.
        """
        if self.sim_time and not self.target.references.ready(stamp_ns):
            self.pending = (stamp_ns, names, positions, efforts)  # its reference is on the way
            return None
        return self._sample(stamp_ns, names, positions, efforts)

    def malformed_displacement(self) -> None:
        """Bytes no JointState parser reads: counted, nothing else."""
        self._drop(MALFORMED)

    def _drop(self, reason: str, detail: str = "") -> None:
        self.dropped[reason] += 1
        self.drop_log.dropped(reason, detail)

    def _sample(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                efforts: Sequence[float]) -> Output | None:
        output = self._answer(stamp_ns, names, positions, efforts)
        if output is not None:
            self.hold.sent.append(output[1])
        return output

    def _answer(self, stamp_ns: int, names: Sequence[str], positions: Sequence[float],
                efforts: Sequence[float]) -> Output | None:
        checked = self.checks.accept(names, positions, stamp_ns, self.watchdog.expired)
        if isinstance(checked, str):
            self._drop(checked, self._foreign(names) if checked == WRONG_JOINT else "")
            return None
        x1, dt = checked
        effort = (efforts[names.index(self.joint)]
                  if len(efforts) == len(names) else math.nan)
        if (healthy := self.drop_log.used()) is not None:
            self.log(logging.INFO, healthy)
        self.resuming = self.watchdog.feed(self.clock()) or self.resuming
        if not self.active:  # controller_state says the output, not the law's last command
            self.resuming = True
            state = list(self.law.state_values())
            state[_COMMAND] = self.safe_output
            return stamp_ns, self.safe_output, tuple(state)
        if not self.heard and not self._hear():
            return stamp_ns, self.safe_output, self.law.state_values()
        self.target.hold(x1, stamp_ns)
        reference, ahead = self.target.at(stamp_ns)
        # open, it stays so while the plant holds 0 V, whatever the commands meanwhile
        closed = self.hold.closed(effort)
        # a resume, the law's first sample, an open loop: the law's reference joins from the
        # stage (an open loop's command, the plant's once it hears it, holds the stage)
        if self.resuming or self.stepped_ns is None or not closed:
            self.target.ramp_from(x1)
        reference, ahead = self.target.ramped(stamp_ns, reference, ahead)
        if self.stepped_ns is not None:  # a gap dt does not cover: the learning keeps its phase
            missed = (stamp_ns - self.stepped_ns) * 1e-9 - dt
            if missed > 0.5 * self.period:
                self.law.skip(missed)
        if self.resuming:
            if ahead != 0.0:
                reference, ahead = tuple(extrapolated(ReferencePoint(*reference), ahead)), 0.0
            self.law.resume_from(self.safe_output, reference, x1)
            self.resuming = False
        elif closed and self.hold.opened:  # the law's state held: its commands go on without a bump
            self.law.hold_learning(self.config.start_ramp + self.law.gains.learning.period)
        self.hold.note(closed, effort)
        self.stepped_ns = stamp_ns
        self.samples += 1
        command = self.law.step(reference, x1, dt, ahead, closed)
        state = self.law.state_values()
        self.health.sample(state[_ERROR], command)
        return stamp_ns, command, state

    def forecast(self, stamp_ns: int) -> tuple[list[int], list[float]] | None:
        """Eq. (P1) after the command the law gave the sample ``stamp_ns``, if one is due
        (``forecast_period``): each predicted command's time after that sample [ns] and the
        commands [V]. None in lockstep, with forecast_horizon 0, if the law did not run on that
        sample or is on its start ramp."""
        if self.sim_time or self.stepped_ns != stamp_ns or self.target.ramping:
            return None
        if (offsets := self.forecasts.offsets(self.law.config.forecast, stamp_ns)) is None:
            return None
        references = np.empty((len(offsets), 3))
        self.target.ahead(stamp_ns, offsets[0], references)
        return offsets, self.law.forecast(references).tolist()

    def _foreign(self, names: Sequence[str]) -> str:
        """A message naming other joints, said with both names."""
        return f"it names {', '.join(names) or 'no joint'}, the controller's joint is {self.joint}"

    def _hear(self) -> bool:
        """Whether voltage_command has a subscriber now; until it has, each sample is held at
        the safe output and the first one heard resumes from it, as after an outage."""
        self.heard = self.listening()
        if self.heard:
            self.log(logging.INFO, "voltage_command has a subscriber: the law runs")
            return True
        if not self.resuming:  # the first such sample
            self.log(logging.INFO, "no subscriber of voltage_command yet: holding"
                     f" {self.safe_output:g} V, the law waits")
        self.resuming = True
        return False

    def check_watchdog(self) -> float | None:
        """The command to publish now, if any: the safe output once when displacement has just
        stopped; in real time also for as long as none comes (before the first sample too): a
        plant (re)started into the loop samples only once it hears a command; and while
        inactive. Under sim time once only, as a stopped clock means nothing is late."""
        if (news := self.drop_log.news()) is not None:
            self.log(logging.WARNING, news)
        stopped = self.watchdog.check(self.clock())
        if stopped and (message := self.drop_log.stopped(self._status().message)) is not None:
            self.log(logging.WARNING, message)
        if stopped or (not self.sim_time and (self.holding or not self.active)):
            self.hold.sent.append(self.safe_output)
            return self.safe_output
        return None

    def report(self) -> Report:
        """The status, WARN too after a watchdog trip in the last report period or while the
        command is saturated, ERROR while a topic has a second publisher; its values say the
        law, the layers and the period's RMS tracking error (:meth:`LoopHealth.report`). Each
        call starts a new period."""
        trips = self.since_report.take(trips=self.watchdog.trips)["trips"]
        status = self._status()
        if not self.active:
            status = replace(status, message=f"inactive: holding {self.safe_output:g} V, the law"
                             f" waits; {status.message}")
        status = rate_report(status, [f"{trips} displacement timeouts since the last"
                                      " report"] if trips else [])
        return self.health.report(status, self.law.config)

    def _status(self) -> Report:
        total = sum(self.dropped.values()) + self.dropped_reference
        values = {"samples": str(self.samples), "open_loop": str(self.open_loop),
                  "dropped_reference": str(self.dropped_reference),
                  **{f"dropped_{reason}": str(n) for reason, n in self.dropped.items()}}
        return watched_report(self.watchdog, "displacement", self.safe_output, values,
                              f"running; {total} messages dropped in all")
