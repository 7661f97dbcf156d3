"""Core tests of the family of stage models (piezo_control.plant.models.family): each preset's loop
width and first mode against its calibration (piezo_control.plant.presets) and as docs/control.md's
table of the stage models prints them, the perturbations, passivity, the exact per-period
solution against scipy's Radau, one kernel for every kind."""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from piezo_control.analysis.simulation import Scenario, simulate, simulate_batch
from piezo_control.plant.characterise import first_mode, hysteresis_loop, loop_width
from piezo_control.plant.models.bouc_wen import BoucWen, hysteresis_after
from piezo_control.plant.models.family import STATE_SIZE
from piezo_control.plant.models.lugre import LuGreParams
from piezo_control.plant.models.mechanics import Mechanics
from piezo_control.plant.presets import PRESETS, PX300_MODE, get_preset, perturbations, perturbed
from piezo_control.plant.stage import Stage
from piezo_control.references.waveforms import Waveform

MODELS = ["px300", "px300_bouc_wen", "px300_pi"]
ALL = [*MODELS, *(f"{name}_creep" for name in MODELS)]
CONTROL_DOC = Path(__file__).resolve().parents[1] / "docs" / "control.md"


def doc_row(name: str) -> list[str]:
    """The cells of the preset's row in docs/control.md's table of the stage models."""
    row = next(line for line in CONTROL_DOC.read_text().splitlines()
               if line.startswith(f"| `{name}` |"))
    return [cell.strip() for cell in row.strip("|").split("|")]


def mode_of(name: str, perturbation: str = "") -> Mechanics:
    model = get_preset(name, perturbation).model
    if isinstance(model, LuGreParams):  # the small-signal mode: bristles and spring in series
        return Mechanics(model.mass, model.force_per_volt, model.stiffness + model.sigma0, 0.0)
    return model.mechanics


# --------------------------------------------------------------------------------------------
# calibration: what each preset measures
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_loop_width_is_the_calibrated_one(name):
    """px300 (LuGre) 11.3 %, Bouc-Wen and PI calibrated to 12.0 %; creep widens each by 1-2 %
    of the span."""
    expected = {"px300": 0.1134, "px300_bouc_wen": 0.1198, "px300_pi": 0.1200}[
        name.removesuffix("_creep")]
    width = loop_width(PRESETS[name])
    if name.endswith("_creep"):
        assert expected + 0.005 < width < expected + 0.02
    else:
        assert width == pytest.approx(expected, abs=5e-4)
    assert f"{100.0 * width:.1f}" == doc_row(name)[4]  # the docs' "loop width [%]"


@pytest.mark.parametrize("name", ALL)
def test_first_mode_is_the_stage_resonance(name):
    """170 Hz undamped, damping ratio 0.05 (Bouc-Wen, PI: exactly, the fit is exact for a
    linear mode) or the LuGre's presliding mode (k + sigma0, damped by its bristle)."""
    frequency, damping = first_mode(PRESETS[name])
    assert f"{frequency:.1f}, {damping:.3f}" == doc_row(name)[5]  # the docs' "first mode"
    if isinstance(PRESETS[name].model, LuGreParams):
        assert 165.0 < frequency < 172.0 and 0.04 < damping < 0.08
    elif name.endswith("_creep"):  # the creep's drift in the fit
        assert frequency == pytest.approx(PX300_MODE.resonance, abs=0.1)
        assert damping == pytest.approx(0.05, abs=2e-3)
    else:
        assert frequency == pytest.approx(PX300_MODE.resonance, rel=1e-6)
        assert PX300_MODE.resonance == pytest.approx(170.0 * math.sqrt(1 - 0.05**2), rel=1e-12)
        assert damping == pytest.approx(0.05, rel=1e-5)


@pytest.mark.parametrize("name", ALL)
def test_loop_spans_the_data_sheet_range(name):
    """The centre line spans 0-240 um over 0-150 V: the loop's mid-point at 75 V is 120 um;
    its extremes lie on the branches, inside the centre line, by about the loop's width."""
    u, x = hysteresis_loop(PRESETS[name])
    assert 0.8 * 240e-6 < np.ptp(x) < 240e-6
    near_mid = np.abs(u - 75.0) < 1.0
    assert np.mean(x[near_mid]) == pytest.approx(120e-6, abs=3e-6)


@pytest.mark.parametrize("name", MODELS)
def test_perturbations_move_what_they_say(name):
    base = PRESETS[name]
    for percent in (20.0, -20.0):
        factor = 1.0 + percent / 100.0
        wider = loop_width(get_preset(name, f"hysteresis{percent:+g}")) / loop_width(base)
        assert (wider - 1.0) * percent > 0.0 and 0.5 < (wider - 1.0) / (factor - 1.0) < 1.5
        _, x = hysteresis_loop(base)
        _, x_gain = hysteresis_loop(get_preset(name, f"gain{percent:+g}"))
        assert np.ptp(x_gain) / np.ptp(x) == pytest.approx(factor, rel=0.05)
        mode = mode_of(name, f"mass{percent:+g}")
        assert mode.mass == pytest.approx(mode_of(name).mass * factor, rel=1e-12)
        stiff = get_preset(name, f"stiffness{percent:+g}")
        stage = Stage(stiff.without_chain())
        stage.reset(100.0)
        assert stage.state[0] == pytest.approx(100.0 * 1.6e-6 / factor, rel=1e-9)
    if not isinstance(base.model, LuGreParams):  # the mode's frequency, exactly
        frequency, _ = first_mode(get_preset(name, "mass+20"))
        assert frequency == pytest.approx(mode_of(name, "mass+20").resonance, rel=1e-6)


def test_presets_and_perturbations():
    assert set(PRESETS) == {"paper", *ALL}
    twice = get_preset("px300_pi", "mass+20 gain-20")
    assert twice == perturbed(perturbed(PRESETS["px300_pi"], "mass", 20.0), "gain", -20.0)
    assert twice.name == "px300_pi+mass+20+gain-20"
    odd = get_preset("px300_bouc_wen", " stiffness+35 ")
    assert odd.model.mechanics.stiffness == pytest.approx(8e4 * 1.35, rel=1e-12)
    assert odd == perturbed(PRESETS["px300_bouc_wen"], "stiffness", 35.0)
    assert get_preset("px300", "") is PRESETS["px300"]
    assert perturbations("mass+20  hysteresis-12.5") == (("mass", 20.0), ("hysteresis", -12.5))
    for bad, reason in (("mass", "not <quantity>"), ("weight+20", "unknown perturbation quantity"),
                        ("gain-100", "must leave gain > 0"), ("mass+20 mass-20", "twice"),
                        ("mass+20,gain-20", "not <quantity>")):
        with pytest.raises(ValueError, match=reason):
            perturbations(bad)
    with pytest.raises(ValueError, match="unknown preset"):
        get_preset("px300+mass+20")
    with pytest.raises(ValueError, match="beta"):
        BoucWen(0.3, 0.01, 0.02, PX300_MODE)
    with pytest.raises(ValueError, match="underdamped"):
        Mechanics(0.07, 0.128, 8e4, 200.0)


# --------------------------------------------------------------------------------------------
# passivity
# --------------------------------------------------------------------------------------------


@pytest.mark.parametrize("name", ALL)
def test_the_loop_dissipates(name):
    """Over a settled cycle the voltage's work on the stage, the loop's area (closed integral
    of u dx), is positive (the loop runs counter-clockwise in the (x, u) plane: hysteresis
    absorbs energy) and of the size its width gives."""
    u, x = hysteresis_loop(PRESETS[name])
    u, x = np.append(u, u[0]), np.append(x, x[0])
    area = float(np.sum(0.5 * (u[1:] + u[:-1]) * np.diff(x)))
    fraction = area / (np.ptp(u) * np.ptp(x))
    width = loop_width(PRESETS[name])
    assert 0.4 * width < fraction < width


@pytest.mark.parametrize("name", ALL)
def test_free_response_loses_energy(name):
    """After a full-range swing the voltage is held: the mode's energy 1/2 m v^2 +
    1/2 k_mode (x - x_end)^2 decays to nothing and never grows over a period (exactly so for
    the operator models, whose mode is linear and damped once the input holds)."""
    preset = PRESETS[name].without_chain()
    stage, mode = Stage(preset), mode_of(name)
    stage.reset(0.0)
    for _ in range(3):
        stage.step(150.0, 1e-3)
    x = []
    v = []
    for _ in range(200):
        stage.step(150.0, 1e-3)
        x.append(stage.state[0])
        v.append(stage.state[1])
    x, v = np.array(x), np.array(v)
    energy = 0.5 * mode.mass * v**2 + 0.5 * mode.stiffness * (x - x[-1]) ** 2
    assert energy[-1] < 1e-6 * energy[0]
    if not isinstance(PRESETS[name].model, LuGreParams) and not name.endswith("_creep"):
        assert np.all(np.diff(energy[:50]) <= 1e-12 * energy[0])


# --------------------------------------------------------------------------------------------
# the exact per-period solution against Radau
# --------------------------------------------------------------------------------------------


def effective_voltages(model, volts):
    """e per period, by a different route than piezo_control.plant.stage: Bouc-Wen's (BW3)
    integrated numerically along each jump of u, the plays (PI2) in numpy."""
    out = np.empty(len(volts))
    if isinstance(model, BoucWen):
        h, u0 = 0.0, volts[0]
        for k, u in enumerate(volts):
            if u != u0:
                s = math.copysign(1.0, u - u0)
                sol = solve_ivp(lambda w, g: [model.alpha - model.beta * g[0]
                                              - model.gamma * abs(g[0])],
                                (0.0, abs(u - u0)), [s * h], method="Radau", rtol=1e-12,
                                atol=1e-12)
                h = s * sol.y[0, -1]
            out[k], u0 = u - h, u
        return out
    plays = np.full(9, volts[0])
    r = np.array(model.thresholds)
    for k, u in enumerate(volts):
        plays = np.clip(plays, u - r, u + r)
        out[k] = model.linear_weight * u + np.dot(model.weights, plays)
    return out


def radau_run(model, volts, period=1e-3):
    """x after every period of (M1) with the creep (C1) as one ODE, e held per period."""
    m = model.mechanics
    creep = model.creep
    e = effective_voltages(model, volts)
    g, tau = np.array(creep.gains), np.array(creep.time_constants)
    y = np.concatenate([[m.force_per_volt * e[0] * creep.settled_gain / m.stiffness, 0.0],
                        g * e[0]])

    def rhs(_, s, drive):
        x, v, c = s[0], s[1], s[2:]
        force = m.force_per_volt * (drive + c.sum())
        return np.concatenate([[v, (force - m.damping * v - m.stiffness * x) / m.mass],
                               (g * drive - c) / tau])

    out = np.empty(len(volts))
    for k in range(len(volts)):
        sol = solve_ivp(rhs, (0.0, period), y, method="Radau", rtol=1e-10, atol=1e-14,
                        args=(e[k],))
        y = sol.y[:, -1]
        out[k] = y[0]
    return out


@pytest.mark.parametrize("name", ["px300_bouc_wen_creep", "px300_pi_creep"])
def test_operator_models_match_radau(name):
    """0.3 s of a 5 Hz sine over most of the range, chain off: within 1e-6 of the span (the
    only approximation is the creep's mean held over each period)."""
    preset = PRESETS[name].without_chain()
    volts = [75.0 + 70.0 * math.sin(2 * math.pi * 5.0 * k * 1e-3) for k in range(300)]
    stage = Stage(preset)
    stage.reset(volts[0])
    x = []
    for u in volts:
        stage.step(u, 1e-3)
        x.append(stage.state[0])
    reference = radau_run(preset.model, volts)
    assert np.ptp(reference) > 150e-6
    assert np.max(np.abs(np.array(x) - reference)) < 1e-6 * np.ptp(reference)


def test_bouc_wen_jump_is_bw4():
    """The closed form (BW4) against (BW3) integrated, across g = 0 and along it."""
    alpha, beta, gamma = 0.33, 1.0 / 45.0, 1.0 / 90.0
    for h, u0, u1 in [(0.0, 10.0, 80.0), (8.0, 100.0, 20.0), (-8.0, 50.0, 51.0),
                      (5.0, 60.0, 140.0), (-3.0, 0.0, -200.0), (2.0, 5.0, 5.0)]:
        s = math.copysign(1.0, u1 - u0)
        sol = solve_ivp(lambda w, g: [alpha - beta * g[0] - gamma * abs(g[0])],
                        (0.0, abs(u1 - u0) + 1e-300), [s * h], rtol=1e-12, atol=1e-13)
        assert hysteresis_after(alpha, beta, gamma, h, u0, u1) == pytest.approx(
            s * sol.y[0, -1] if u1 != u0 else h, abs=1e-9)
    # bounded by alpha / (beta + gamma) from h = 0
    h, u = 0.0, 0.0
    for target in (150.0, 0.0, 150.0, 70.0, 80.0, -50.0):
        h, u = hysteresis_after(alpha, beta, gamma, h, u, target), target
        assert abs(h) <= alpha / (beta + gamma)


# --------------------------------------------------------------------------------------------
# one kernel for every kind
# --------------------------------------------------------------------------------------------


def test_state_layout_and_rest():
    for name in ALL:
        stage = Stage(PRESETS[name])
        assert len(stage.state) == STATE_SIZE
        # 0 V command: mid-travel (to the D/A's step, 0.3 mV: 5 nm)
        assert stage.displacement == pytest.approx(0.0, abs=5e-9)


def test_batch_of_different_models_equals_scalar_runs():
    """The offline loop steps every kind through the one entry; a batch may mix them."""
    pi = dict(mode="pi", kp=12501.0, ki=4.17e6, voltage_min=-7.5, voltage_max=7.5)
    base = Scenario(PRESETS["px300_bouc_wen"], pi, Waveform("sine", 50e-6, 0.0, 2.0), 0.3)
    models = [PRESETS["px300_bouc_wen"].model, PRESETS["px300_pi_creep"].model,
              get_preset("px300_bouc_wen", "mass-20").model]
    scenarios = [replace(base, preset=replace(base.preset, model=model), seed=i)
                 for i, model in enumerate(models)]
    batch = simulate_batch(scenarios)
    for i, scenario in enumerate(scenarios):
        run = simulate(scenario)
        assert np.array_equal(batch.displacement[:, i], run.displacement)
        assert np.array_equal(batch.command[:, i], run.command)
        # closed and tracking (PI alone leaves the hysteresis' error: 4-9 um on 50 um)
        assert np.sqrt(np.mean((run.displacement - run.reference)[100:] ** 2)) < 12.5e-6


RUN = """
import numpy as np, sys
from piezo_control.plant.presets import PRESETS
from piezo_control.plant.stage import Stage
out = []
for name in ("px300_bouc_wen_creep", "px300_pi_creep", "px300_creep"):
    stage = Stage(PRESETS[name])
    for k in range(300):
        stage.step(7.0 * np.sin(0.05 * k) ** 3, 1e-3)
        out.append(stage.state)
np.save(sys.argv[1], np.array(out))
"""


def test_compiled_models_equal_their_python_source(tmp_path):
    """As the LuGre kernel (test_core_simulation): no fastmath, the same numbers as Python."""
    pure, compiled = tmp_path / "pure.npy", tmp_path / "compiled.npy"
    for path, env in ((pure, {"NUMBA_DISABLE_JIT": "1"}), (compiled, {})):
        subprocess.run([sys.executable, "-c", RUN, str(path)], check=True, timeout=300,
                       env={**os.environ, **env})
    assert np.array_equal(np.load(pure), np.load(compiled))


def test_the_plant_runs_a_drawn_stage_by_its_seed():
    """`stage_seed` gives the plant node the family's stage of that seed (its perturbation on
    top, its own noise), the stage `piezo tune` is tried on; a stage of several axes refuses it."""
    from piezo_control.plant.config import PlantConfig
    from piezo_control.plant.random_stages import draw_stage

    drawn = draw_stage(1003)
    assert PlantConfig.of({"stage_seed": 1003}).model() == drawn
    assert PlantConfig.of({"stage_seed": 1003, "perturbation": "mass+20"}).model() == perturbed(
        drawn, "mass", 20.0)
    assert PlantConfig.of({"stage_seed": 1003}).model() != PlantConfig.of({}).model()
    with pytest.raises(ValueError, match="stage_seed"):
        PlantConfig.of({"stage_seed": 3, "preset": "px300_xy"})
