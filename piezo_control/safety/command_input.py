"""The plant's input, without ROS: the latest finite command (zero-order hold), 0 V once
commands stop (:class:`CommandInput`), and the controller's forecast of the next
commands it steps on while a command is late (:class:`ForecastInput`, eq. (P1)). A
hardware driver on the same topics uses them as the simulated plant does.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

from piezo_control.safety.diagnostics import Report, SinceReport, rate_report
from piezo_control.safety.watchdog import Watchdog, watched_report

LOST_AFTER = 20  # [steps] CommandInput: owed this long while commands come, an answer was lost

# Over one report period (about 1 s): a share of plant steps without a fresh command above
# STALE_WARN, or any watchdog trip, is a loop not holding its rate (WARN). Fewer than
# MIN_STEPS steps say nothing of the rate.
STALE_WARN = 0.05
MIN_STEPS = 100


class CommandInput:
    """The plant's input: the latest finite command (zero-order hold), 0 V once none came for
    longer than ``timeout``: a dead controller must not leave its last voltage on the stage.

    ``stale`` counts the steps taken without the command of the latest sample (a late or lost
    one). The controller answers each sample once, in order: ``answered`` holds while every
    sample published (:meth:`sampled`) has had its command, so a late answer to an older sample
    is not taken for the newest one's (the plant would otherwise step on it without waiting,
    and stay a sample behind for as long as the answers stay late). A stale step takes the
    command the controller's forecast (eq. (P1), ``forecast``) predicted for that sample, if it
    has one; ``forecasted`` counts those steps.

    Parameters
    ----------
    timeout : float
        No command for this long [s] and the stage gets 0 V (the watchdog's timeout).
    joint : str
        The joint whose forecasts are taken.
    period : float
        The plant's sample period [s].
    """

    def __init__(self, timeout: float, joint: str, period: float) -> None:
        self.timeout = timeout
        self.forecast = ForecastInput(joint, period)
        self.reset()

    def reset(self) -> None:
        """Back to the start: 0 V, counters cleared, watchdog not armed."""
        self.watchdog = Watchdog(self.timeout)
        self.since_report = SinceReport()
        self.value = 0.0
        self.fresh = False  # a command came since the last step
        self.unanswered = 0  # samples published whose command has not come
        self.sample_ns = 0  # the stamp of the latest sample published
        self.forecast.reset()
        self.forecasted = 0
        self.owed_steps = 0  # steps in a row that had commands but not the latest sample's
        self.steps = self.stale = self.dropped = 0

    @property
    def answered(self) -> bool:
        """The latest sample's command has come (and every one before it)."""
        return self.fresh and self.unanswered == 0

    def sampled(self, stamp_ns: int) -> None:
        """The sample stamped ``stamp_ns`` was published: its command is owed."""
        self.unanswered += 1
        self.sample_ns = stamp_ns

    def receive(self, value: float, now: float) -> None:
        """A command arrived: it answers the oldest sample owed, and is held if finite.

        Parameters
        ----------
        value : float
            The command [V]; NaN or inf is dropped (counted).
        now : float
            Its arrival on the monotonic clock [s].
        """
        self.unanswered = max(self.unanswered - 1, 0)  # a NaN answers its sample too
        if not math.isfinite(value):  # never drive the stage with NaN/inf
            self.dropped += 1
            return
        self.value, self.fresh = value, True
        self.watchdog.feed(now)

    def malformed(self) -> None:
        """A message that is no Float64 (bytes no parser reads): dropped, like a NaN."""
        self.dropped += 1

    def take(self, now: float) -> float:
        """The command to hold over the next step.

        Parameters
        ----------
        now : float
            The monotonic clock [s] (the watchdog's).

        Returns
        -------
        float
            The latest finite command, the forecast's for a late one, or 0 V once the
            watchdog expired [V].
        """
        self.steps += 1
        owed = self.unanswered > 0
        if owed or not self.fresh:
            self.stale += 1
        # Commands came but not the latest sample's, LOST_AFTER steps in a row: one was lost (a
        # full subscriber history drops samples), not late; count from the latest again. Fewer
        # is a controller catching up after a stall: its answers still come, a few samples late.
        self.owed_steps = self.owed_steps + 1 if owed and self.fresh else 0
        if self.owed_steps >= LOST_AFTER:
            self.unanswered = self.owed_steps = 0
        self.fresh = False
        self.watchdog.check(now)
        if self.watchdog.expired:
            return 0.0
        if owed and (predicted := self.forecast.command_for(self.sample_ns)) is not None:
            self.forecasted += 1
            return predicted
        return self.value

    def report(self) -> Report:
        """The health since start, WARN too if the last report period had over STALE_WARN
        stale steps or a watchdog trip (each call starts a new period).

        Returns
        -------
        Report
            The level, a message, and the counts and shares by name.
        """
        share = self.stale / self.steps if self.steps else 0.0
        recent = self.since_report.take(steps=self.steps, stale=self.stale,
                                        trips=self.watchdog.trips)
        recent_share = recent["stale"] / recent["steps"] if recent["steps"] else 0.0
        values = {"steps": str(self.steps), "stale": str(self.stale),
                  "stale_share": f"{share:.6f}", "recent_stale_share": f"{recent_share:.6f}",
                  "dropped_commands": str(self.dropped), "forecast_steps": str(self.forecasted),
                  "dropped_forecasts": str(self.forecast.dropped)}
        problems = []
        if recent["steps"] >= MIN_STEPS and recent_share > STALE_WARN:
            problems.append(f"{recent_share:.0%} of the last {recent['steps']} steps without a"
                            " fresh command")
        if recent["trips"]:
            problems.append(f"{recent['trips']} command timeouts since the last report")
        return rate_report(watched_report(self.watchdog, "command", 0.0, values, "running"),
                           problems)


# A forecast's (joint_names, each command's time after its sample [ns], the commands [V]), read
# from the message only when a late command needs it (on few steps: parsing costs more than the
# step).
Contents = tuple[Sequence[str], Sequence[int], Sequence[float]]


class ForecastInput:
    """The plant's side of eq. (P1): the newest forecast, and the command it predicts for a
    sample. ``dropped`` counts the forecasts refused: malformed, for another joint, a non-finite
    command, or not one rising positive time a command.

    Parameters
    ----------
    joint : str
        The joint whose forecasts are taken.
    period : float
        The plant's sample period [s]: a forecast's command stands for a sample within half of
        it.
    """

    def __init__(self, joint: str, period: float) -> None:
        self.joint = joint
        self.half_period_ns = round(0.5 * period * 1e9)
        self.dropped = 0
        self.reset()

    def refuse(self) -> None:
        """A forecast refused before it is kept (unreadable, or not an answer yet)."""
        self.dropped += 1

    def reset(self) -> None:
        """No forecast kept (the count of those refused stays)."""
        self.stamp_ns: int | None = None  # of the sample whose command the forecast follows
        self._contents: Callable[[], Contents] | None = None
        self._read: Contents | None = None

    def receive(self, stamp_ns: int, contents: Callable[[], Contents]) -> None:
        """A forecast of the sample stamped ``stamp_ns``: kept if it is the newest;
        ``contents()`` reads it (ValueError if it is malformed).

        Parameters
        ----------
        stamp_ns : int
            The stamp of the sample the forecast follows [ns].
        contents : callable () -> Contents
            Reads the joint names, each command's time after the stamp [ns] and the commands
            [V], only when a late command needs them.
        """
        if self.stamp_ns is None or stamp_ns > self.stamp_ns:
            self.stamp_ns, self._contents, self._read = stamp_ns, contents, None

    def command_for(self, stamp_ns: int) -> float | None:
        """The predicted command of the sample stamped ``stamp_ns``, if the newest forecast has
        one (within half a period of its time).

        Parameters
        ----------
        stamp_ns : int
            The sample's stamp [ns].

        Returns
        -------
        float or None
            The command [V]; None without a usable forecast for that sample.
        """
        if self.stamp_ns is None or stamp_ns <= self.stamp_ns or not self._usable():
            return None
        assert self._read is not None
        _, offsets, commands = self._read
        after = stamp_ns - self.stamp_ns
        j = min(max(round(after / offsets[0]) - 1, 0), len(offsets) - 1)
        if abs(offsets[j] - after) > self.half_period_ns:
            return None
        return commands[j]

    def _usable(self) -> bool:
        if self._contents is not None:
            contents, self._contents = self._contents, None
            try:
                names, offsets, commands = contents()
            except ValueError:
                names, offsets, commands = (), (), ()
            if (list(names) == [self.joint] and len(offsets) == len(commands) > 0
                    and all(math.isfinite(u) for u in commands)
                    and all(a < b for a, b in zip((0, *offsets), offsets))):
                self._read = names, offsets, commands
            else:
                self.dropped += 1
        return self._read is not None
