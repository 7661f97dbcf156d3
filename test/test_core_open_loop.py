"""Core test of the controller runtime's open loop (piezo_control.control.runtime): samples whose
effort says the plant is not applying the commands (after a link cut, its command path back
later than the displacement) are neither integrated, adapted nor learned, and counted; on the
offline PX300 stage (no ROS)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from ros_helpers import demo_params

from piezo_control.control.runtime import ControllerRuntime
from piezo_control.params.interface import STATE_FIELDS
from piezo_control.plant.presets import PX300
from piezo_control.plant.stage import Stage
from piezo_control.safety.plant_hold import applied

DT = 1e-3
MS = 1_000_000  # [ns]
GAINS = demo_params()["controller"]
WAVE = {"waveform": "sine", "amplitude": 10e-6, "offset": 50e-6, "frequency": 5.0,
        "edge_time": 0.01}
CUT, BACK, HEARD = 1000, 1500, 1650  # samples: the link cut, back, the plant applying again
WATCHDOG = 100  # samples: the plant's command timeout, then it holds 0 V
ESTIMATES = ("ke_hat", "theta0_hat", "theta1_hat", "theta2_hat", "theta3_hat")
FIELD = {name: i for i, name in enumerate(STATE_FIELDS)}


class Clock:
    """The runtime's clock, set by the test [s]."""

    def __init__(self) -> None:
        self.now = 0.0

    def __call__(self) -> float:
        return self.now


def cut_and_deaf(mode: str, efforts: bool) -> tuple[ControllerRuntime, np.ndarray]:
    """A 5 Hz sine of 10 um about 50 um on the PX300 stage; the link cut for 0.5 s from t = 1 s
    (the plant's watchdog holds 0 V after 0.1 s), then the samples reach the controller again
    but the plant holds 0 V for 150 ms more before it applies the commands. Each sample's
    effort (if ``efforts``) is the command the stage held over the period before it. Rows:
    sample, reference, displacement, the runtime's open_loop count, the command the stage held
    over the period after the sample, the integrator and the
    estimates after the sample (NaN where the link was cut), the learned correction's sum of
    squares [m^2]."""
    clock = Clock()
    rt = ControllerRuntime.of(dict(GAINS, mode=mode, period=DT, displacement_timeout=0.1,
                                   feedforward="lugre" if mode == "adaptive" else "hysteresis"),
                              clock=clock, sim_time=False, listening=lambda: True)
    rt.on_generator_parameters(WAVE)
    stage, held, sent, rows = Stage(PX300), 0.0, 0.0, []
    w = 2.0 * math.pi * WAVE["frequency"]
    for k in range(2500):
        clock.now = k * DT
        xm = WAVE["offset"] + WAVE["amplitude"] * math.sin(w * k * DT)
        state = (math.nan,) * len(STATE_FIELDS)
        if CUT <= k < BACK:
            if (safe := rt.check_watchdog()) is not None:
                sent = safe
        else:
            rt.on_reference(k * MS, ["stage"], ((xm,), (WAVE["amplitude"] * w
                                                        * math.cos(w * k * DT),), (0.0,)))
            _, sent, state = rt.on_displacement(k * MS, ["stage"], [stage.measure()],
                                                (held,) if efforts else ())
        if k < CUT or k >= HEARD:
            held = sent
        elif k >= CUT + WATCHDOG:
            held = 0.0
        rows.append((k, xm, stage.measure(), rt.open_loop, held, state[FIELD["integrator"]],
                     *(state[FIELD[name]] for name in ESTIMATES),
                     float(np.sum(rt.law.memory[0] ** 2))))
        stage.step(held, DT)
    return rt, np.array(rows)


def rms(rows: np.ndarray, start: int, stop: int) -> float:
    """The RMS tracking error [m] over samples start .. stop - 1."""
    return float(np.sqrt(np.mean((rows[start:stop, 1] - rows[start:stop, 2]) ** 2)))


@pytest.mark.parametrize("mode", ["pi", "adaptive"])
def test_an_open_loop_is_neither_integrated_adapted_nor_learned(mode):
    """Measured (adaptive, learning on): without efforts theta3_hat winds up from -0.96 to 32
    while the plant holds 0 V, and the RMS error is 31 um over the 100 ms after the plant
    applies the commands again, 8.1 um over the 250 ms after, 0.76 um and 0.25 um over the next
    two 250 ms; with them theta3_hat stays -0.96 and the error is 36 um (the law's reference
    joining from the stage over start_ramp, 0.1 s), 0.25 um, 0.052 um, 0.028 um (0.053 um
    before the cut). PI (hysteresis feedforward): the integrator winds up from 0.77 V to 4.4 V
    without efforts, stays 0.79 V with them."""
    rt_blind, blind = cut_and_deaf(mode, efforts=False)
    rt, rows = cut_and_deaf(mode, efforts=True)
    assert rt_blind.open_loop == 0 and rt_blind.report().values["open_loop"] == "0"
    # the loop seen open from a few samples after the resume (once the command left the held
    # 0 V by EFFORT_TOLERANCE) up to the first sample whose effort is a command sent
    opened = np.flatnonzero(np.diff(rows[:, 3]) > 0) + 1
    assert BACK < opened[0] < BACK + 10 and opened[-1] == HEARD
    assert rt.open_loop == len(opened) == HEARD - opened[0] + 1
    assert rt.report().values["open_loop"] == str(rt.open_loop)
    # integrator, estimates and the learned correction held through the open samples
    assert rows[CUT - 1, -1] > 0.0  # learned before the cut
    held = rows[opened[0]:HEARD + 1, 5:]
    assert np.array_equal(held, np.broadcast_to(held[0], held.shape))
    if mode == "adaptive":
        theta3 = 6 + ESTIMATES.index("theta3_hat")
        assert abs(rows[HEARD, theta3] - rows[BACK, theta3]) < 0.1
        assert blind[HEARD, theta3] - blind[BACK, theta3] > 10.0  # the wind-up prevented
        # tracking recovered: under 1 um RMS from 100 ms after the plant applies again, under
        # 0.1 um from 350 ms, as before the cut; the wound-up loop is not yet
        assert rms(rows, HEARD + 100, HEARD + 350) < 1e-6 < rms(blind, HEARD + 100, HEARD + 350)
        assert rms(rows, HEARD + 350, 2500) < 0.1e-6 < rms(blind, HEARD + 350, 2500)
        assert rms(rows, 500, CUT) < 0.1e-6
    else:
        assert abs(rows[HEARD, 5] - rows[BACK, 5]) < 0.05  # [V]
        assert blind[HEARD, 5] - blind[BACK, 5] > 1.0  # [V] the wind-up prevented
    # the plant takes up the commands without a jump: the open loop's held the stage where it
    # was, and the law's reference joins the reference from there over start_ramp
    steps = np.abs(np.diff(rows[HEARD - 1:, 4]))
    blind_steps = np.abs(np.diff(blind[HEARD - 1:, 4]))
    print(f"\n{mode}: largest step of the applied command after the plant hears again"
          f" {steps.max():.3f} V ({blind_steps.max():.3f} V without efforts), peak"
          f" {1e6 * rows[HEARD:, 2].max():.1f} um ({1e6 * blind[HEARD:, 2].max():.1f} um)")
    assert steps.max() < 0.25 < blind_steps.max()
    assert rows[HEARD:, 2].max() < 62e-6 < blind[HEARD:, 2].max()  # the reference: 60 um


def test_only_the_plants_0_V_hold_against_other_commands_is_an_open_loop():
    """A late command's step on its forecast (eq. (P1)) holds a value beyond those sent (seen in
    a two-host run: 2.47 V after commands of 0.47-2.18 V): applied. 0 V while the controller
    sent 0 V within the last HOLD_WINDOW (its own resume from 0 V, one sample of latency):
    applied. No effort (NaN) or no command sent yet: applied."""
    assert applied(2.47, [0.47, 1.5, 2.18])
    assert not applied(0.0, [0.5, 0.6, 0.7])
    assert applied(0.0, [0.005, 0.3, 0.5])
    assert applied(math.nan, [0.5, 0.6, 0.7]) and applied(0.0, [])
