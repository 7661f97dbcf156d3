"""The design of each layer from the identified stage (piezo_control.tuning.model): the law's
gains by loop shaping on the identified mode with a command delay, the learning from the
identified closed loop's own response, the rest from the fits; then a small search over
offline runs of the identified model (never the true stage).

Rules (chosen on the design stages of piezo_control.plant.random_stages.DESIGN_SEEDS, px300,
px300_bouc_wen and px300_pi; docs/tuning.md):

1. The law (eq. (15)): of a grid of k1, k2, velocity_cutoff and beta_3, those whose linear loop
   (tuning.loop) is stable at the command delay the record shows (IdentifiedStage.delay) with
   the mode's mass, stiffness and gain each +/-20 % (every corner) and half its damping, with
   ROBUST_GAIN_MARGIN nominal; among them the largest damping gain k1 + k2 (what rings
   without repeating the learning cannot take out), then the least peak of T, the law's
   reference to the position. None stable: the same grid behind a notch (N1) at the mode.
2. The learning (eq. (L3)-(L4)): f_L and zeta_L invert T's peak, the lead is the whole samples
   (LEADS) that best align L T, and Q's cutoff is the highest that keeps rho
   (tuning.loop.convergence) at or below 1 - CONVERGENCE_MARGIN at the record's command delay
   and every later one of DELAYS, on every corner and with half the mode's damping, where the
   linear loop is stable there (where it is not, the friction holds the loop and rule 3's
   check decides), at most TOP_CUTOFF x the mode.
3. The search: the first SEARCHED laws of rule 1's order (of LATE_TRIED) whose loop, with rule
   2's learning, stays bounded with every command DELAYS[-1] samples late on the identified
   model at every corner and with half the damping (BOUNDED_LATE, step by step); each with
   each of LEARNING_GAINS scored on the identified model and on it with the mass or the
   stiffness +/-20 % or half the mode's damping (tuning.prediction) by the geometric mean of
   its errors over their targets, times the square of the worst ratio where that is above 1
   (:func:`design_score`), the worst of the six; the best still bounded late everywhere is
   the design.
4. The higher-Q learning: for the design's law and gain, the learning convergent at the
   record's delay alone (rule 2 with one delay: Q's cutoff as high as that delay allows, where
   one lead for four delays keeps it lower). It replaces rule 2's only where its rho at
   DELAYS[-1] is below 1 on every corner where the linear loop is stable there (cheap, first),
   it scores better (rule 3), and the loop with it stays bounded with every command 1 to
   DELAYS[-1] samples late on every corner for LONG_LATE_DURATION
   (piezo_control.tuning.late_check.bounded_long): a learning that does not converge late runs
   away slowly, after rule 3's 4 s.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from piezo_control.plant.presets import Preset
from piezo_control.tuning import loop
from piezo_control.tuning.late_check import (
    bounded_everywhere,
    bounded_long,
    late_presets,
)
from piezo_control.tuning.learning_design import (
    CONVERGENCE_MARGIN,
    Learning,
    design_learning,
    learning_convergence,
)
from piezo_control.tuning.loop import DELAYS, LOW_DAMPING, corner_modes, nominal_mode
from piezo_control.tuning.model import IdentifiedStage
from piezo_control.tuning.prediction import (
    STANDARD,
    targets,
    tracking_batch,
    worst_ratio,
)

ROBUST_GAIN_MARGIN = 6.0  # [dB] at no extra delay, nominal
K1 = (30.0, 60.0, 100.0, 300.0)  # [1/s]
K2 = (5.0, 20.0, 50.0, 100.0)  # [1/s]
LOAD_RATES = (1.0, 0.3, 0.1)  # x load_rate: the integral action, lowered if it must be
VELOCITY_CUTOFF = (2.65, 5.0)  # x the mode: px300's 450 Hz at 170 Hz, and faster
LEARNING_GAINS = (0.3, 0.45)
LATE_TRIED = 24  # laws of rule 1's order checked bounded late, at most
SEARCHED = 2  # laws bounded late the search tries
# As config/px300_demo.yaml (docs/control.md says why); rates scaled by the mode's wn^2 where
# the law's integral actions act through the stiffness.
PX300_WN2 = (2.0 * math.pi * 170.0) ** 2
LEARNING_ADAPTATION = 0.21  # kappa of (L5)
PI_AT_MODE = 0.5  # PI's loop gain at the mode (6 dB below the demo's 0.98)
PI_CORNER = 4.167e6 / 12501.0  # [1/s] the demo's ki / kp
LEAKAGE = 0.2  # [1/s]


def load_rate(stage: IdentifiedStage) -> float:
    """beta_3 [1/s^2]: px300's 1e5 x (wn / 2 pi 170 Hz)^2 (its integral action is on the
    position through the stiffness)."""
    return 1e5 * stage.wn**2 / PX300_WN2


@dataclass
class Design:
    """A controller for the stage, and why.

    Parameters
    ----------
    stage : IdentifiedStage
        What it was designed on.
    law : loop.Law
        The law's linear part.
    learning : Learning
        The learning's design.
    margins : list of loop.Margins
        At each of DELAYS, nominal.
    robust : bool
        Its linear loop stable on every corner of CORNERS and with half the damping, and
        the identified model's loop bounded with every command DELAYS[-1] samples late.
    predicted : dict of str to float
        RMS error [m] on each reference of STANDARD, on the identified model.
    goal : dict of str to float
        The targets [m] for the stage's noise.
    searched : int
        Offline runs of the identified model the search made.
    parameters : dict of str to object
        The controller's parameters.
    reasons : dict of str to str
        Where each value came from, one line each.
    """

    stage: IdentifiedStage
    law: loop.Law
    learning: Learning
    margins: list[loop.Margins]
    robust: bool
    predicted: dict[str, float]
    goal: dict[str, float]
    searched: int
    parameters: dict[str, object] = field(default_factory=dict)
    reasons: dict[str, str] = field(default_factory=dict)


def design_score(errors: dict[str, float], goal: dict[str, float]) -> float:
    """Rule 3's score: every reference counts, one over its target the most."""
    worst = worst_ratio(errors, goal)
    if not math.isfinite(worst):
        return math.inf
    ratios = [errors[name] / goal[name] for name in errors]
    return math.exp(float(np.mean(np.log(ratios)))) * max(worst, 1.0) ** 2


def robust_laws(stage: IdentifiedStage) -> tuple[list[tuple[float, loop.Law]], bool]:
    """Laws of the grid, best first, as (peak |T|, law); and whether any is robust (rule 1)."""
    mode = nominal_mode(stage)
    # the spring the law and the friction feedforward cancel together: theta1_hat x and s0 z,
    # z = x in presliding (small corrections)
    theta1 = stage.wn**2
    beta3 = load_rate(stage)
    _, z = loop.unit_circle(stage.period, loop.STABILITY_POINTS)
    # at the delay the record shows
    plants = [m.response(z) * z ** (-float(stage.delay)) for m in corner_modes(mode)]
    nyquist = 0.5 / stage.period

    def score(law: loop.Law) -> float | None:
        c = law.controller(z, stage.period)
        if not all(loop.encircles_nothing(1.0 + c * plant) for plant in plants):
            return None
        if loop.margins(mode, law, stage.delay).gain < ROBUST_GAIN_MARGIN:
            return None
        t = law.forward(z, stage.period) * plants[-1] / (1.0 + c * plants[-1])
        return float(np.max(np.abs(t)))

    def grid(notch: float) -> list[tuple[float, loop.Law]]:
        found = []
        for k1, k2, scale, rate in itertools.product(K1, K2, VELOCITY_CUTOFF, LOAD_RATES):
            cutoff = min(scale * stage.frequency, nyquist)
            laws = [loop.Law(k1, k2, stage.ke, theta1, cutoff, notch, 1.0, beta3 * rate * factor,
                             LEAKAGE) for factor in (1.0, LEARNING_ADAPTATION)]
            peaks = [score(law) for law in laws]  # learning off, on (L5)
            if None not in peaks:
                found.append((peaks[1], laws[1]))
        # the most damping first (the ringing the learning cannot take out does not repeat),
        # then the least peak
        return sorted(found, key=lambda item: (-(item[1].k1 + item[1].k2), item[0]))

    found = grid(0.0)
    if found:
        return found, True
    notched = grid(min(stage.frequency, 0.95 * nyquist))
    if notched:
        return notched, True
    smallest = loop.Law(K1[0], K2[0], stage.ke, theta1, VELOCITY_CUTOFF[0] * stage.frequency,
                        0.0, 1.0, beta3 * LOAD_RATES[-1] * LEARNING_ADAPTATION, LEAKAGE)
    return [(math.inf, smallest)], False


def searched_laws(laws: list[tuple[float, loop.Law]],
                  bounded: Callable[[loop.Law, float], bool]) -> list[loop.Law]:
    """Rule 3's laws: the first SEARCHED of rule 1's order (at most LATE_TRIED tried) that stay
    bounded late on every corner (``bounded``, of a law and its learning's gain) at the
    largest gain. None bounded: the most damping law and the least peak of T."""
    found: list[loop.Law] = []
    for _, law in laws[:LATE_TRIED]:
        if bounded(law, max(LEARNING_GAINS)):
            found.append(law)
            if len(found) == SEARCHED:
                break
    if found:
        return found
    least = min(laws, key=lambda item: item[0])[1]
    return [laws[0][1]] + ([least] if least is not laws[0][1] else [])


def controller_parameters(stage: IdentifiedStage, law: loop.Law,
                          learning: Learning) -> tuple[dict[str, object], dict[str, str]]:
    """Every parameter of the controller for the design, with where each came from."""
    lugre, hysteresis = stage.lugre, stage.hysteresis
    ke = stage.ke
    k = stage.sliding_stiffness
    damping = 2.0 * stage.damping * stage.wn / ke  # [V s/m] of the mode
    s1 = min(lugre.bristle_damping if lugre else 0.0, damping)
    mode = f"the {stage.frequency:.1f} Hz mode ({stage.mode_source})"
    rate = stage.wn**2 / PX300_WN2
    values: dict[str, tuple[object, str]] = {
        "mode": ("adaptive", "eq. (15)-(17), the law the design is for"),
        "voltage_min": (-7.5, "the amplifier's 0 V (75 V offset, gain 10): the chain assumed"),
        "voltage_max": (7.5, "the amplifier's 150 V"),
        "kp": (PI_AT_MODE * 2.0 * stage.damping * LOW_DAMPING / stage.gain,
               f"PI (mode pi): loop gain {PI_AT_MODE:g} at the mode, half its damping"),
        "ki": (PI_AT_MODE * 2.0 * stage.damping * LOW_DAMPING / stage.gain * PI_CORNER
               * stage.frequency / 170.0, "PI: px300's ki / kp (333 1/s) x the mode / 170 Hz"),
        "regressor": ("desired", "phi from (xm, xm'): holds the command delay (docs/control.md)"),
        "k1": (law.k1, "error gain: the most damping k1 + k2 of the laws stable with mass,"
               " stiffness, gain +/-20 %, bounded 3 samples late"),
        "k2": (law.k2, "damping gain: as k1"),
        "velocity_cutoff": (law.velocity_cutoff, f"velocity low-pass,"
                            f" x{law.velocity_cutoff / stage.frequency:.2f} {mode}: as k1"),
        "ke_initial": (ke, f"KE = wn^2 x small-signal gain {stage.gain * 1e6:.3f} um/V, {mode}"),
        "theta0_initial": ((lugre.coulomb if lugre else 0.0) * ke, "fc x KE, the friction fit"),
        "theta1_initial": (k * ke, f"sliding stiffness theta1/KE of eq. (10) ({k:.4g} V/m) x KE"),
        "theta2_initial": (max(damping - s1, 0.0) * ke, "the mode's damping less s1, x KE"),
        "theta3_initial": (0.0, "no load"),
        "beta_k": (0.0, "KE_hat fixed"),
        "beta_0": (1e4 * rate, "px300's friction rate x (wn / 2 pi 170 Hz)^2"),
        "beta_1": (0.0, "stiffness estimate fixed"),
        "beta_2": (0.0, "viscous estimate fixed"),
        "beta_3": (law.beta3 / LEARNING_ADAPTATION, f"the integral action:"
                   f" x{law.beta3 / LEARNING_ADAPTATION / load_rate(stage):g} px300's load rate x"
                   " (wn / 2 pi 170 Hz)^2, as k1"),
        "sgn_width": (max(1e-3, 3.0 * stage.noise / stage.period / math.sqrt(2.0)),
                      "sgn's boundary layer: 1 mm/s or 3 x the noise's velocity"),
        "leakage": (LEAKAGE, "estimates relax to the initial values over 5 s (drift)"),
        "notch_frequency": (law.notch_frequency, "the notch (N1): only where the law needs it"
                            " to be stable" if law.notch_frequency else
                            "no notch: the law is stable without one"),
        "notch_quality": (law.notch_quality, "wide: the mode moves +/-20 %"),
        "learning": ("repetitive", "eq. (L1)-(L5)"),
        "learning_period": (0.0, "the reference generator's period"),
        "learning_gain": (learning.gain, "gamma: searched on the identified model"),
        "learning_lead": (learning.lead * stage.period, "whole samples aligning L T's phase"),
        "learning_cutoff": (learning.cutoff, f"Q: highest with rho <= {1 - CONVERGENCE_MARGIN:g}"
                            " on mass, stiffness, gain +/-20 % at"
                            f" {learning.delays[0]}-{learning.delays[-1]} samples of command"
                            " delay"),
        "learning_bound": (30e-6, "B, a margin on the correction (as the demo)"),
        "learning_filter_frequency": (learning.filter_frequency, "f_L: T's peak (its inverse)"),
        "learning_filter_damping": (learning.filter_damping, "zeta_L: 1-3 x T's peak damping"),
        "learning_adaptation": (LEARNING_ADAPTATION, "kappa of (L5) as the demo (estimates"
                                " wander at 1), in the loop's analysis"),
        "forecast_horizon": (0.03, "eq. (P1): covers a 20 ms stall just before a forecast"),
        "forecast_period": (0.01, "a forecast every 10 ms"),
    }
    if lugre is not None:
        values["feedforward"] = ("lugre", f"eq. (H3)-(H4): the friction fit explains the slow"
                                 f" sines to {lugre.fit_rms * 1e3:.1f} mV")
        for name, value in lugre.parameters().items():
            values[name] = (value, "fit_lugre on the slow sines")
        values["feedforward_bristle_damping"] = (
            min(s1, damping), "s1 fitted, at most the mode's damping (slow sines hardly show it)")
    elif hysteresis is not None:
        values["feedforward"] = ("hysteresis", "eq. (H1): no friction fit")
    else:
        values["feedforward"] = ("none", "no feedforward fits the record")
    if hysteresis is not None:
        for name, value in hysteresis.parameters().items():
            values[name] = (value, "fit_hysteresis on the slow sines (feedforward hysteresis)")
        values["feedforward_weight_0"] = (hysteresis.weights[0] - k,
                                          "w_0 fitted, less the law's theta1 / KE")
        values["feedforward_lead"] = (0.0, "none: the law sees the reference on time")
    params = {name: value for name, (value, _) in values.items()}
    return params, {name: why for name, (_, why) in values.items()}


def higher_learning(stage: IdentifiedStage, law: loop.Law, learning: Learning, score: float,
                    presets: list[Preset],
                    goal: dict[str, float]) -> tuple[Learning, dict[str, float]] | None:
    """Rule 4 for the design's ``law`` and ``learning`` (of rule 3's ``score`` on ``presets``):
    the learning convergent at the record's delay alone and its predicted errors, where it
    passes; None where it does not."""
    higher = design_learning(stage, law, learning.gain, (stage.delay,))
    if higher.cutoff <= learning.cutoff:
        return None
    # NaN (no corner's linear loop stable that late) passes: the runs late decide
    if learning_convergence(stage, law, higher)[DELAYS[-1]] >= 1.0:
        return None
    params, _ = controller_parameters(stage, law, higher)
    every = tracking_batch(presets, params)
    if max(design_score(errors, goal) for errors in every) >= score:
        return None
    later = [d for d in reversed(DELAYS) if d > stage.delay]
    if not all(bounded_long(preset, params, stage.period, d)
               for d in later for preset in late_presets(stage)):
        return None
    return higher, every[0]


def design(stage: IdentifiedStage, progress: Callable[[str], None] = lambda _: None) -> Design:
    """The controller for ``stage``: rules 1-4 of the module.

    Parameters
    ----------
    stage : IdentifiedStage
        From the identification record.
    progress : callable (str) -> None, optional
        Told what is being done, for a person waiting.

    Returns
    -------
    Design
    """
    progress("the law: loop shaping on the identified mode, mass, stiffness, gain +/-20 %")
    laws, robust = robust_laws(stage)
    goal = targets(stage.noise)
    nominal = stage.preset()
    # the identified model and its mode moved (mass, stiffness +/-20 %), one chain for all
    presets = [nominal] + [replace(nominal, model=stage.preset(**{name: factor}).model)
                           for name, factor in (("mass", 0.8), ("mass", 1.2), ("stiffness", 0.8),
                                                ("stiffness", 1.2), ("damping", LOW_DAMPING))]
    learned: dict[tuple[loop.Law, float], Learning] = {}
    late: dict[tuple[loop.Law, float], bool] = {}

    def learning_of(law: loop.Law, gain: float) -> Learning:
        if (law, gain) not in learned:
            learned[law, gain] = design_learning(stage, law, gain)
        return learned[law, gain]

    def bounded(law: loop.Law, gain: float) -> bool:
        if (law, gain) not in late:
            params, _ = controller_parameters(stage, law, learning_of(law, gain))
            late[law, gain] = bounded_everywhere(stage, params)
        return late[law, gain]

    searched = 0
    progress(f"{DELAYS[-1]} samples of command delay on the identified model, every corner")
    candidates = searched_laws(laws, bounded)
    scored = []
    for number, law in enumerate(candidates):
        progress(f"the learning and its search on the identified model: law {number + 1} of"
                 f" {len(candidates)}")
        for gain in LEARNING_GAINS:
            learning = learning_of(law, gain)
            params, _ = controller_parameters(stage, law, learning)
            every = tracking_batch(presets, params)
            searched += len(every) * len(every[0])
            scored.append((max(design_score(errors, goal) for errors in every), law, learning,
                           every[0]))
    scored.sort(key=lambda item: item[0])
    best = next((item for item in scored if bounded(item[1], item[2].gain)), None)
    robust = robust and best is not None
    score, law, learning, predicted = best or scored[0]
    if robust:
        progress("the learning convergent on time alone: its rho and runs late, every corner")
        higher = higher_learning(stage, law, learning, score, presets, goal)
        if higher is not None:
            learning, predicted = higher
    learning = replace(learning, convergence=learning_convergence(stage, law, learning))
    params, reasons = controller_parameters(stage, law, learning)
    mode = nominal_mode(stage)
    return Design(stage, law, learning, [loop.margins(mode, law, d) for d in DELAYS], robust,
                  predicted, goal, searched, params, reasons)


__all__ = ["DELAYS", "Design", "Learning", "STANDARD", "design"]
