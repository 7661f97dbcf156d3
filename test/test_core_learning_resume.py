"""The learning across an outage of the displacement (a cut link, a stopped plant): while no
samples come it records nothing, and after the resume it learns none of the transient (the ramp
back from where the stage fell, its settling), then learns again. Core only: the runtime fed by
the test, the stage's answer made up so the errors are known."""

from __future__ import annotations

import pytest

from piezo_control.control.runtime import ControllerRuntime

DT = 1e-3  # [s]
MS = 1_000_000  # [ns]
N = 100  # samples of the learning's period (learning_period 0.1 s)
TARGET = 10e-6  # [m] the constant reference
RAMP = 0.05  # [s] start_ramp
CONFIG = {"mode": "pi", "kp": 1000.0, "ki": 1e5, "period": DT, "start_ramp": RAMP,
          "displacement_timeout": 0.05, "learning": "repetitive", "learning_period": N * DT,
          "learning_gain": 0.5, "learning_lead": 0.0}


class Loop:
    """The runtime on the test's clock; ``sample(k, x1)`` is the sample at k ms."""

    def __init__(self) -> None:
        self.now = 0.0
        self.rt = ControllerRuntime.of(CONFIG, sim_time=False, clock=lambda: self.now,
                                       listening=lambda: True)

    def sample(self, k: int, x1: float) -> None:
        self.now = k * DT
        self.rt.on_reference(k * MS, ["stage"], ((TARGET,), (0.0,), (0.0,)))
        self.rt.on_displacement(k * MS, ["stage"], [x1])

    @property
    def correction(self):
        return self.rt.law.memory[0, :N]


@pytest.mark.parametrize("resume_phase", [0, 30, 70])
def test_the_resumes_transient_is_not_learned_and_the_learning_goes_on(resume_phase):
    loop = Loop()
    for k in range(5 * N):  # on target: nothing to learn
        loop.sample(k, TARGET)
    assert not loop.correction.any()
    # the displacement stops for 0.3 s: the watchdog holds the safe output
    loop.now = (5 * N + 300) * DT
    assert loop.rt.check_watchdog() == 0.0 and loop.rt.holding
    # it comes back at the given phase, the stage first where 0 V left it, then for a period
    # and a half (the ramp back and the settling) short of the reference
    resumed = 9 * N + resume_phase
    for k in range(resumed, resumed + int(RAMP / DT)):
        loop.sample(k, 0.0)
    for k in range(resumed + int(RAMP / DT), resumed + N + N // 2):
        loop.sample(k, 0.9 * TARGET)
    for k in range(resumed + N + N // 2, resumed + 6 * N):
        loop.sample(k, TARGET)
    assert not loop.correction.any(), "the learning learned the resume's transient"
    # then a steady error is learned as before the outage
    start = resumed + 6 * N
    for k in range(start, start + 3 * N):
        loop.sample(k, TARGET - 1e-6)
    assert loop.correction.min() > 0.0
