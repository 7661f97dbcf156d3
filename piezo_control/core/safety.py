"""What the nodes do with bad input and dead peers, without ROS (the nodes only wire it up).

- ``Watchdog``: an input stream is dead once nothing came for longer than its timeout.
- ``DisplacementChecks``: the controller's checks of each displacement sample (joint, finite
  value, stamps strictly increasing) and its dt; the controller runtime
  (piezo_control.core.controller_runtime) counts what they drop.
- ``CommandInput``: the plant's input: the latest finite command, 0 V once commands stop.
- ``DropLog``: what the controller says of the samples it drops: once what and why.
- ``Report``: a node's health for diagnostic_msgs/DiagnosticStatus (level, message, counts);
  ``SinceReport`` and ``rate_report``: WARN when a loop did not hold its rate since the last one.

Times are seconds of a monotonic clock supplied by the caller: liveness is real time, whatever
clock the stamps run on.
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Callable, Sequence
from dataclasses import dataclass, replace

from piezo_control.core.forecast import ForecastInput

OK, WARN, ERROR = 0, 1, 2  # the levels of diagnostic_msgs/DiagnosticStatus
LOST_AFTER = 20  # [steps] CommandInput: owed this long while commands come, an answer was lost
MAX_GAP_PERIODS = 5  # a stamp gap above this many periods (a pause, a restart) uses the nominal

# Why a displacement sample is dropped (the keys of ControllerRuntime.dropped).
WRONG_JOINT = "wrong_joint"  # the joint is not in name[]
EMPTY = "empty"  # no position for the joint
NON_FINITE = "non_finite"
DUPLICATE = "duplicate_stamp"
OUT_OF_ORDER = "out_of_order_stamp"
MALFORMED = "malformed"  # bytes that are no JointState
DROP_REASONS = (WRONG_JOINT, EMPTY, NON_FINITE, DUPLICATE, OUT_OF_ORDER, MALFORMED)
# The likely cause, said with the reason (wrong_joint's detail names both joints).
DROP_HINTS = {EMPTY: "no position for the joint", NON_FINITE: "a sensor fault?",
              DUPLICATE: "unstamped samples?",
              OUT_OF_ORDER: "two publishers, or a clock that went back?",
              MALFORMED: "bytes that are no JointState"}
HEALTHY_SAMPLES = 100  # samples used in a row: the drops said are over

# Over one report period (about 1 s): a share of plant steps without a fresh command above
# STALE_WARN, or any watchdog trip, is a loop not holding its rate (WARN). Fewer than
# MIN_STEPS steps say nothing of the rate.
STALE_WARN = 0.05
MIN_STEPS = 100

Log = Callable[[int, str], None]  # (logging level, message): what a node should log


@dataclass(frozen=True)
class Report:
    """One DiagnosticStatus: level (OK/WARN/ERROR), a message, named values."""

    level: int
    message: str
    values: dict[str, str]


class DropLog:
    """What to say of dropped displacement samples, for a log read by people: each reason once
    (with its count and likely cause) until the stream is healthy again, HEALTHY_SAMPLES used
    in a row, which is said too. A watchdog trip that only the drops caused (every sample since
    the last one used dropped, e.g. unstamped samples, all duplicates) is said once as well,
    not at each of the trips that follow each sample the restart lets through."""

    def __init__(self) -> None:
        self._clear()

    def _clear(self) -> None:
        self.counts: Counter[str] = Counter()  # since the stream was last healthy
        self.details: dict[str, str] = {}
        self.new: set[str] = set()  # reasons not said yet
        self.since_used = 0  # drops since the last sample used
        self.streak = 0  # samples used in a row
        self.starved_said = False

    def dropped(self, reason: str, detail: str = "") -> None:
        if reason not in self.counts:
            self.new.add(reason)
        self.counts[reason] += 1
        self.details[reason] = detail or DROP_HINTS.get(reason, "")
        self.since_used += 1
        self.streak = 0

    def used(self) -> str | None:
        """A sample used; the message once the drops said are over."""
        self.since_used = 0
        self.streak += 1
        if self.streak < HEALTHY_SAMPLES or not self.counts:
            return None
        said = ", ".join(f"{reason} {n}" for reason, n in self.counts.items())
        self._clear()  # healthy: anything dropped next is news
        return f"displacement used again, {HEALTHY_SAMPLES} samples in a row, after drops ({said})"

    def news(self) -> str | None:
        """The reasons dropped since the last call and not said yet, with counts and causes."""
        if not self.new:
            return None
        said = "; ".join(f"{reason} ({self.details[reason]}), {self.counts[reason]} so far"
                         for reason in self.counts if reason in self.new)
        self.new.clear()
        return f"displacement dropped: {said}"

    def stopped(self, message: str) -> str | None:
        """The watchdog's ``message`` as it trips: always for a stream that went silent; for one
        starved by drops, once, saying so."""
        if not self.since_used:
            return message
        if self.starved_said:
            return None
        self.starved_said = True
        return f"{message}: every sample since the last one used was dropped"


class SinceReport:
    """Counts since the previous report: ``take`` gives each count's increase since its last
    call and starts a new period."""

    def __init__(self) -> None:
        self.last: dict[str, int] = {}

    def take(self, **counts: int) -> dict[str, int]:
        increase = {name: n - self.last.get(name, 0) for name, n in counts.items()}
        self.last = counts
        return increase


def rate_report(report: Report, problems: Sequence[str]) -> Report:
    """``report``, made WARN by the loop's ``problems`` (rate not held) if it was OK."""
    if report.level != OK or not problems:
        return report
    return replace(report, level=WARN, message="not holding the rate: " + "; ".join(problems))


class Watchdog:
    """Expires when no input came for longer than ``timeout`` seconds since the last one.

    Not armed before the first input (``waiting``): a node that never got any has nothing to
    lose. ``trips`` counts the outages.
    """

    def __init__(self, timeout: float) -> None:
        self.timeout = timeout
        self.last: float | None = None
        self.expired = False
        self.trips = 0

    @property
    def waiting(self) -> bool:
        return self.last is None

    def feed(self, now: float) -> bool:
        """An input arrived at ``now``; True if it ends an outage."""
        resumed = self.expired
        self.last, self.expired = now, False
        return resumed

    def check(self, now: float) -> bool:
        """True once per outage: when the input has just been silent for longer than timeout."""
        if self.expired or self.last is None or now - self.last <= self.timeout:
            return False
        self.expired = True
        self.trips += 1
        return True


def joint_value(names: Sequence[str], values: Sequence[float], joint: str) -> float | str:
    """The joint's value, or the reason (WRONG_JOINT, EMPTY, NON_FINITE) it cannot be used."""
    if joint not in names:
        return WRONG_JOINT
    index = names.index(joint)
    if len(values) <= index:
        return EMPTY
    value = float(values[index])
    return value if math.isfinite(value) else NON_FINITE


class DisplacementChecks:
    """The checks of each displacement sample: the joint's value is there and finite, the
    stamps strictly increase. ``accept`` gives (x1, dt), or the reason it drops the sample."""

    def __init__(self, joint: str, period: float) -> None:
        self.joint = joint
        self.period = period
        self.previous_ns: int | None = None

    def accept(self, names: Sequence[str], positions: Sequence[float], stamp_ns: int,
               restart: bool) -> tuple[float, float] | str:
        """(x1, dt) of a usable sample, else the reason (DROP_REASONS) it is dropped. dt is the
        stamps' difference, or the nominal period for the first sample and after a gap of over
        MAX_GAP_PERIODS periods. ``restart``: after an outage any stamp starts the stream
        again, as a restarted plant may restart its clock (simulated time) and its samples
        must not all look out of order."""
        x1 = joint_value(names, positions, self.joint)
        if isinstance(x1, str):
            return x1
        continuing = self.previous_ns is not None and not restart
        dt = self.period
        if continuing:
            if stamp_ns == self.previous_ns:
                return DUPLICATE
            if stamp_ns < self.previous_ns:
                return OUT_OF_ORDER
            gap = (stamp_ns - self.previous_ns) * 1e-9
            if gap <= MAX_GAP_PERIODS * self.period:
                dt = gap
        self.previous_ns = stamp_ns
        return x1, dt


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
        """The command to hold over the next step."""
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
        stale steps or a watchdog trip (each call starts a new period)."""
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


def watched_report(watchdog: Watchdog, stream: str, held: float, values: dict[str, str],
                   running: str) -> Report:
    """WARN before the first input and while holding ``held`` volts, else OK with ``running``;
    the values gain the watchdog's (``<stream>_timeouts``, ``<stream>_timeout``, holding)."""
    values = {**values, f"{stream}_timeouts": str(watchdog.trips),
              f"{stream}_timeout": f"{watchdog.timeout:g}", "holding": str(watchdog.expired)}
    if watchdog.waiting:
        return Report(WARN, f"waiting for {stream}: holding {held:g} V", values)
    if watchdog.expired:
        return Report(WARN, f"{stream} stopped for over {watchdog.timeout:g} s: holding {held:g} V",
                      values)
    return Report(OK, running, values)
