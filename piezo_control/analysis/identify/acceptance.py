"""What of the fits goes into the controller's parameter file: each fit that explains its record
well enough (its quality bound), each of its values in its parameter's range and the whole set a
configuration the controller builds (CONTROLLER_PARAMS, ControllerConfig, over the defaults);
a fit that fails is left out whole, with why. The feedforward that explains the record best
(the lower command residual on the samples held out of both fits) is chosen where the
controller takes it with the file's other values.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

from piezo_control.analysis.identify.dynamics import Identification
from piezo_control.analysis.identify.friction import LuGreFit
from piezo_control.analysis.identify.hysteresis import HysteresisFit
from piezo_control.params.spec import Value

if TYPE_CHECKING:
    from piezo_control.analysis.frequency_response import Resonance

COMMAND_SHARE = 0.025  # a feedforward's command residual, fitted or held out, of its RMS
MOTION_SHARE = 1.0  # eq. (10)'s free run's RMS error of the motion's RMS: else no better than 0
RESONANCE_DB = 3.0  # [dB] RMS of the mode's fit (F2) to the sweep's magnitude


def dynamics_problem(result: Identification) -> str | None:
    """Why eq. (10)'s fit does not describe the stage, or None: its free run's RMS error is
    above MOTION_SHARE of the motion's RMS (a free run of eq. (10) no better than none; not
    looked at where the motion's RMS is not known)."""
    if not math.isfinite(result.simulation_rms):
        return "its free run diverges"
    if result.simulation_rms > MOTION_SHARE * result.motion_rms:
        return (f"its free run's RMS error ({result.simulation_rms * 1e6:.3g} um) is above"
                f" {MOTION_SHARE:g} x the motion's RMS ({result.motion_rms * 1e6:.3g} um)")
    return None


def resonance_problem(mode: Resonance) -> str | None:
    """Why the mode's fit (F2) does not describe the sweep, or None: its RMS error in log
    magnitude is above RESONANCE_DB."""
    if not mode.fit_rms_db <= RESONANCE_DB:
        return f"its fit's RMS error ({mode.fit_rms_db:.3g} dB) is above {RESONANCE_DB:g} dB"
    return None


def feedforward_problem(fit: HysteresisFit | LuGreFit) -> str | None:
    """Why a feedforward's fit does not explain its record, or None: its command residual, on
    the samples fitted or those held out, is above COMMAND_SHARE of the command's RMS (not
    looked at where that RMS is not known)."""
    if math.isnan(fit.command_rms):
        return None
    bound = COMMAND_SHARE * fit.command_rms
    for what, rms in (("fitted", fit.fit_rms), ("held out", fit.held_out_rms)):
        if not (rms <= bound or (what == "held out" and math.isnan(rms))):
            return (f"its command residual {what} ({rms * 1e3:.3g} mV) is above"
                    f" {COMMAND_SHARE:.1%} of the command's RMS ({fit.command_rms:.3g} V)")
    return None


@dataclass
class ParameterSet:
    """The values of the file, its comments, what was left out and the feedforward chosen.

    Parameters
    ----------
    values : dict of str to value
        The controller's parameters, each one it takes.
    comments : list of str
        One line each (without ``#``): how well each fit written fits.
    left_out : dict of str to str
        What was left out (a fit, or ``feedforward``) and why.
    feedforward : str or None
        The feedforward that explains the record best of those written; None if none.
    choice : str
        Why it is (each one's held-out command residual); "" if none.
    """

    values: dict[str, Value] = field(default_factory=dict)
    comments: list[str] = field(default_factory=list)
    left_out: dict[str, str] = field(default_factory=dict)
    feedforward: str | None = None
    choice: str = ""

    def add(self, name: str, values: Mapping[str, Value], comment: str,
            problem: str | None = None) -> bool:
        """The fit ``name``'s ``values``, unless its ``problem``, a value's range or the set
        with them refuses it (then left out, with why); whether added."""
        from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
        from piezo_control.params.spec import validated

        if problem is None:
            try:
                validated(CONTROLLER_PARAMS, values, allow_read_only=True)
                ControllerConfig.of({**self.values, **values})
            except ValueError as error:
                problem = f"the controller refuses it: {error}"
        if problem is not None:
            self.left_out[name] = problem
            return False
        self.values.update(values)
        self.comments.append(comment)
        return True


def parameter_set(result: Identification, hysteresis: HysteresisFit | None = None,
                  lugre: LuGreFit | None = None, notch: Mapping[str, float] | None = None,
                  left_out: Mapping[str, str] | None = None) -> ParameterSet:
    """What the controller's file holds of the fits (the module's docstring).

    Parameters
    ----------
    result : Identification
        Eq. (10)'s fit: the initial estimates.
    hysteresis, lugre : HysteresisFit or LuGreFit, or None, optional
        The feedforwards' fits.
    notch : mapping of str to float or None, optional
        ``notch_frequency`` [Hz] and ``notch_quality`` (Resonance.notch_parameters).
    left_out : mapping of str to str or None, optional
        What was left out before (a fit refused) and why.

    Returns
    -------
    ParameterSet
    """
    chosen = ParameterSet(left_out=dict(left_out or {}))
    chosen.add("eq. (10)", result.parameters(),
               f"Initial estimates of eq. (10): displacement fit RMS {result.fit_rms * 1e6:.3f}"
               f" um, free-run RMS {result.simulation_rms * 1e6:.3f} um over {result.samples}"
               " samples.", dynamics_problem(result))
    written = {}
    for name, fit, equation in (("hysteresis", hysteresis, "(H1)"),
                                ("lugre", lugre, "(H3)-(H4)")):
        if fit is not None and chosen.add(
                name, fit.parameters(), f"Feedforward {name} eq. {equation}: command fit RMS"
                f" {fit.fit_rms * 1e3:.1f} mV" + ("." if math.isnan(fit.held_out_rms) else
                                                  f", held out {fit.held_out_rms * 1e3:.1f} mV."),
                feedforward_problem(fit)):
            written[name] = fit
    if notch is not None:
        chosen.add("notch", dict(notch), f"Notch eq. (N1) on the identified resonance,"
                   f" {notch['notch_frequency']:.1f} Hz (notch_frequency 0 turns it off).")
    if written:
        _choose_feedforward(chosen, written)
    return chosen


def _choose_feedforward(chosen: ParameterSet,
                        written: Mapping[str, HysteresisFit | LuGreFit]) -> None:
    """``feedforward: <best>`` where the controller takes it with the rest, else why not."""
    def residual(fit: HysteresisFit | LuGreFit) -> float:
        return fit.fit_rms if math.isnan(fit.held_out_rms) else fit.held_out_rms

    best = min(written, key=lambda name: residual(written[name]))
    chosen.feedforward = best
    said = ", ".join(f"{name} {residual(fit) * 1e3:.3g} mV"
                     + (" fitted" if math.isnan(fit.held_out_rms) else "")
                     for name, fit in written.items())
    why = f"explains the record best (command residual held out: {said})"
    chosen.choice = f"feedforward {best} {why}"
    if not chosen.add("feedforward", {"feedforward": best}, chosen.choice + "."):
        chosen.left_out["feedforward"] = (f"{best} {why}, but is not set:"
                                          f" {chosen.left_out['feedforward']}")
