"""Property tests (hypothesis) of the core controller: whatever the inputs, finite or not, and
whatever valid gains, the command is finite and inside the voltage limits, and the adaptive
estimates stay inside their projection bounds; an initial estimate outside its bound is
refused."""

from __future__ import annotations

import math

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.control.controller import Controller
from piezo_control.params.spec import Value
from piezo_control.references.waveforms import ReferencePoint

# Plausible values exercise the dynamics; any float (NaN, inf, huge, subnormal) the guards.
ANY_FLOAT = st.floats(allow_nan=True, allow_infinity=True)


def signal(scale: float) -> st.SearchStrategy[float]:
    return st.one_of(st.floats(-scale, scale), ANY_FLOAT)


PERIOD = st.one_of(st.just(1e-3), st.floats(0.0, 0.1), ANY_FLOAT)
REFERENCE = st.builds(ReferencePoint, signal(1e-4), signal(1e-2), signal(10.0))
STEP = st.tuples(REFERENCE, signal(1.2e-4), PERIOD)
FREE = ("kp", "ki", "k1", "k2", "beta_k", "beta_0", "beta_1", "beta_2", "beta_3",
        "theta0_initial", "theta1_initial", "theta2_initial", "theta3_initial", "theta_bound",
        "sgn_width", "dead_zone", "velocity_cutoff")


def in_range(name: str) -> st.SearchStrategy[float]:
    spec = CONTROLLER_PARAMS[name]
    return st.floats(spec.low, spec.high)


@st.composite
def gains(draw: st.DrawFn) -> dict[str, Value]:
    """Any valid parameter set: each value in its range, the configuration's cross-checks met."""
    cfg: dict[str, Value] = {name: draw(in_range(name)) for name in FREE}
    cfg["mode"] = draw(st.sampled_from(("pi", "adaptive")))
    cfg["regressor"] = draw(st.sampled_from(("measured", "desired")))
    cfg["ke_min"], cfg["ke_initial"], cfg["ke_max"] = sorted(
        draw(in_range("ke_initial")) for _ in range(3))
    low, high = sorted(draw(in_range("voltage_min")) for _ in range(2))
    if low == high:
        high = low + 1.0
    cfg["voltage_min"], cfg["voltage_max"] = low, high
    # An initial estimate outside its own bound is refused; below 1 the bound is theta_bound.
    limit = float(cfg["theta_bound"]) if float(cfg["theta_bound"]) < 1.0 else math.inf
    for i in range(4):
        cfg[f"theta{i}_initial"] = max(-limit, min(limit, float(cfg[f"theta{i}_initial"])))
    return cfg


def bound(cfg: dict[str, Value], i: int) -> float:
    return float(cfg["theta_bound"]) * max(1.0, abs(float(cfg[f"theta{i}_initial"])))


def check(ctl: Controller, u: float) -> None:
    cfg = ctl.config.values()
    assert math.isfinite(u) and float(cfg["voltage_min"]) <= u <= float(cfg["voltage_max"])
    state = ctl.state()
    assert float(cfg["ke_min"]) <= state["ke_hat"] <= float(cfg["ke_max"])
    for i in range(4):
        assert abs(state[f"theta{i}_hat"]) <= bound(cfg, i)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(cfg=gains(), steps=st.lists(STEP, max_size=40), switch=st.integers(0, 40))
def test_command_finite_in_limits_and_estimates_bounded(
    cfg: dict[str, Value], steps: list[tuple[ReferencePoint, float, float]], switch: int
) -> None:
    ctl = Controller(cfg)
    for k, (reference, x1, dt) in enumerate(steps):
        if k == switch:  # a live mode switch seeds the other law (bumpless): bounds still hold
            ctl.configure({"mode": "pi" if cfg["mode"] == "adaptive" else "adaptive"})
        check(ctl, ctl.step(reference, x1, dt))


@settings(max_examples=100, deadline=None)
@given(cfg=gains(), bad=st.lists(STEP, min_size=1, max_size=10))
def test_unusable_samples_change_nothing(
    cfg: dict[str, Value], bad: list[tuple[ReferencePoint, float, float]]
) -> None:
    """A step with a non-finite input holds the last command and leaves the state as it was."""
    ctl = Controller(cfg)
    good = ReferencePoint(1e-5, 0.0, 0.0)
    ctl.step(good, 0.0, 1e-3)
    before = ctl.state()
    for reference, x1, dt in bad:
        values = (*reference, x1, dt)
        if all(map(math.isfinite, values)):
            continue
        assert ctl.step(reference, x1, dt) == before["command"]
        assert ctl.state() == before


def test_an_initial_estimate_outside_its_bound_is_refused() -> None:
    """Below 1 the bound is theta_bound itself: an initial estimate beyond it would put the first
    step onto the bound; on it, it is taken."""
    with pytest.raises(ValueError, match=r"theta3_initial \(0.8\) must lie within its bound"):
        Controller({"mode": "adaptive", "theta_bound": 0.5, "theta3_initial": 0.8})
    assert Controller({"mode": "adaptive", "theta_bound": 0.5,
                       "theta3_initial": 0.5}).state()["theta3_hat"] == 0.5
