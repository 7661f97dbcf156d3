"""DeadlineLoop's wait for a late input (the plant's command_grace), with a stub node and
executor on a virtual monotonic clock that only waits advance: the order of events, the waits
and the budget each wait is given are then the loop's alone, whatever else the machine runs."""

from __future__ import annotations

import pytest

from piezo_control.ros import executor as executor_module
from piezo_control.ros.executor import DeadlineLoop

PERIOD = 0.01  # [s]
GRACE = 0.003  # [s]


class VirtualTime:
    """The ``time`` the loop reads: monotonic() stands still but for sleep()."""

    def __init__(self) -> None:
        self.now = 1000.0  # [s]

    def monotonic(self) -> float:
        return self.now

    def sleep(self, seconds: float) -> None:
        self.now += max(seconds, 0.0)


time = VirtualTime()


@pytest.fixture(autouse=True)
def virtual_time(monkeypatch: pytest.MonkeyPatch) -> VirtualTime:
    monkeypatch.setattr(executor_module, "time", time)
    return time


class Clock:
    def now(self) -> object:
        return type("Time", (), {"nanoseconds": 0})()


class Node:
    def get_clock(self) -> Clock:
        return Clock()


class Executor:
    """spin_once waits a little; ``events`` are (monotonic time, action) run once due."""

    def __init__(self) -> None:
        self.events: list[tuple[float, object]] = []

    def spin_once(self, timeout_sec: float) -> None:
        time.sleep(min(timeout_sec, 1e-4))
        now = time.monotonic()
        for event in [e for e in self.events if e[0] <= now]:
            self.events.remove(event)
            event[1]()

    def between_samples(self) -> None:
        """No parameter requests to answer."""


class Stop:
    def __init__(self) -> None:
        self.stopped = False

    def __bool__(self) -> bool:
        return self.stopped


def test_a_tick_waits_for_its_input_up_to_the_grace_and_keeps_its_stamp():
    executor, stop = Executor(), Stop()
    ready = {"value": True}
    ticks: list[tuple[int, int, float, bool]] = []  # k, stamp, monotonic time, ready then
    loop: DeadlineLoop

    def tick(k: int, stamp_ns: int) -> None:
        ticks.append((k, stamp_ns, time.monotonic(), ready["value"]))
        deadline = start + (k + 1) * PERIOD
        if k == 0:  # the input of tick 1 comes 1 ms after its deadline
            ready["value"] = False
            executor.events.append((deadline + 0.001, lambda: ready.update(value=True)))
        elif k == 1:  # the input of tick 2 never comes
            ready["value"] = False
        elif k == 2:
            ready["value"] = True
        else:
            stop.stopped = True

    loop = DeadlineLoop(Node(), 1.0 / PERIOD, tick, ready=lambda: ready["value"], grace=GRACE)
    start = time.monotonic()
    loop.run(executor, stop)
    assert [k for k, *_ in ticks] == [0, 1, 2, 3]
    assert [stamp for _, stamp, *_ in ticks] == [round(k * PERIOD * 1e9) for k in range(4)]
    late = [t - (start + k * PERIOD) for k, _, t, _ in ticks]  # the loop's t0 is >= start
    assert ticks[1][3] and late[1] >= 0.001  # tick 1 waited for its input
    assert not ticks[2][3] and late[2] >= GRACE  # tick 2 stepped without it after the grace
    assert late[1] < late[2]
    # on the virtual clock, exactly: the input seen at the stub's next 0.1 ms spin, the grace
    assert late == pytest.approx([0.0, 0.0011, GRACE, 0.0], abs=1e-9)


def test_a_tick_woken_late_takes_the_input_that_came_and_waits_for_each_while_catching_up():
    """A plant held off the CPU past a tick's grace: the command that came meanwhile is
    taken, and each tick it is behind with waits up to the grace for its own."""
    executor, stop = Executor(), Stop()
    ready = {"value": True}
    ticks: list[tuple[int, bool]] = []  # k, ready then

    def tick(k: int, stamp_ns: int) -> None:
        ticks.append((k, ready["value"]))
        now = time.monotonic()
        if k in (0, 1):  # the next tick's input comes 1 ms after this one
            ready["value"] = False
            executor.events.append((now + 0.001, lambda: ready.update(value=True)))
        if k == 0:  # then a stall: ticks 1 and 2 are due at once when it ends
            time.sleep(2 * PERIOD + 2 * GRACE)
        if k == 2:
            stop.stopped = True

    DeadlineLoop(Node(), 1.0 / PERIOD, tick, ready=lambda: ready["value"],
                 grace=GRACE).run(executor, stop)
    assert ticks == [(0, True), (1, True), (2, True)]


def test_catching_up_a_tick_waits_up_to_a_period_while_the_inputs_come():
    """Held off with the plant, a producer answers from a backlog: more than a period behind,
    each tick waits up to a period for its input while the last tick had its own, the grace
    once one did not come (a dead producer must not keep the plant behind)."""
    executor, stop = Executor(), Stop()
    ready = {"value": True}
    ticks: list[tuple[int, bool]] = []  # k, ready then
    budgets: dict[int, float] = {}  # k: the time the wait for its input was given [s]

    def tick(k: int, stamp_ns: int) -> None:
        ticks.append((k, ready["value"]))
        ready["value"] = False
        if k == 0:  # a stall of three periods; then tick 1's input comes after twice the grace
            time.sleep(3 * PERIOD)
            executor.events.append((time.monotonic() + 2 * GRACE,
                                    lambda: ready.update(value=True)))
        stop.stopped = k == 3  # after tick 1 no input comes

    loop = DeadlineLoop(Node(), 1.0 / PERIOD, tick, ready=lambda: ready["value"], grace=GRACE)
    wait_for_ready = loop._wait_for_ready

    def recorded(executor_: object, until: float) -> bool:
        budgets[len(ticks)] = until - time.monotonic()
        return wait_for_ready(executor_, until)

    loop._wait_for_ready = recorded
    loop.run(executor, stop)
    assert ticks == [(0, True), (1, True), (2, False), (3, False)]
    assert budgets[1] > 2 * GRACE and budgets[2] > 2 * GRACE  # catching up, inputs came
    assert budgets[3] == pytest.approx(GRACE, abs=1e-9)  # the last one did not come
    assert budgets == pytest.approx({0: GRACE, 1: PERIOD, 2: PERIOD, 3: GRACE}, abs=1e-9)
