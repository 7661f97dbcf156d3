"""Plant presets: the paper's simulation model, the PX300 stage as a family of models, and
perturbations of each.

``paper``: eq. (1)-(5) exactly with the values under Fig. 2 of the paper (which are Table I of
Canudas de Wit et al., 1995). No spring, no signal chain: the command is the actuator voltage.

``px300``: the piezosystem jena PX300 of Section IV, calibrated from its data sheet:

- travel 0-240 um over 0-150 V and stiffness 0.08 N/um: k = 8e4 N/m and
  K_E = k * 240 um / 150 V = 0.128 N/V (the static centre line of the loop spans the range);
- hysteresis: in sliding the friction force is about fc, so a quasi-static loop is 2 fc / k wide;
  fc = 1.0 N gives 25 um, 10.4 % of the range, and fs = 1.2 N widens it at the reversals
  (piezo_control.plant.characterise measures 11.3 % for a full-range 1 Hz sine);
- sigma0 = 6e4 N/m puts the bristle's presliding range fs / sigma0 at 20 um, so each
  reversal starts on the shallow slope K_E / (k + sigma0) and bends into the steep sliding slope
  K_E / k: the rounded loop of a piezo stack rather than the sharp corners of a stiff bristle;
- first resonance 170 Hz small-signal, where the stiffness is k + sigma0:
  m = (k + sigma0) / (2 pi 170 Hz)^2 = 0.1227 kg;
- sigma1 = 10 N s/m and sigma2 = 2 N s/m give a damping ratio of about 0.05 at the resonance,
  lightly damped as a flexure stage is;
- vs = 1e-4 m/s: a full-range 1 Hz sine peaks at 0.75 mm/s, so the loop is nearly
  rate-independent below 0.1 Hz and the Stribeck drop acts at the fast part of the cycle;
- the signal chain: 16-bit D/A over +/-10 V, an amplifier of gain 10 whose offset knob sits at
  75 V (0 V command = mid-travel, so the bipolar sensor's zero and the command's zero coincide),
  clamped to the actuator's 0-150 V; a 41.67 mV/um capacitive sensor zeroed at mid-travel
  (120 um, so +/-120 um is +/-5 V) into a 12-bit A/D over +/-5 V (LSB 0.059 um).

The same stage as the other models of piezo_control.plant.models.family, each calibrated to the same
data sheet
(piezo_control.plant.characterise measures each; the tests check the figures):

- ``px300_bouc_wen`` (piezo_control.plant.models.bouc_wen): k and K_E as px300, so the loop's centre
  line spans 0-240 um over 0-150 V (h is odd over a symmetric cycle); beta + gamma = 1/30 V^-1 (h
  settles over ~30 V after a reversal: a rounded loop), gamma = beta / 2, and alpha = 0.33
  for a 12.0 % loop; m = k / (2 pi 170 Hz)^2 and c for a damping ratio of 0.05 (the mode's
  only stiffness is k here): 169.8 Hz damped;
- ``px300_pi`` (piezo_control.plant.models.prandtl_ishlinskii): nine plays of thresholds 7.5 .. 67.5
  V (tenths of the half range), weights falling as exp(-r / 20 V), scaled (0.212 exp(-r / 20 V)) for
  a 12.0 % loop; w_0 = 1 - sum w_i, so the centre line spans the range; the mode as Bouc-Wen's;
- ``<model>_creep``: each with creep (piezo_control.plant.models.creep), three elements of 0.1, 1
  and 10 s and gains 0.016: Jung & Gweon's gamma of 1.5 % a decade from 0.1 to 10 s; K_E is divided
  by 1 + sum g_i, so the settled displacement keeps the data sheet's 1.6 um/V and mid-travel at
  0 V of command.

Perturbations (the plant's ``perturbation``): ``<quantity><+/-percent>``, several space-separated
(``mass+20``, ``gain-20 hysteresis+20``), each scaling one quantity of the preset by
1 + percent / 100:

- ``mass``: m (the resonance moves by 1 / sqrt(1 + percent / 100));
- ``gain``: K_E (the static gain);
- ``hysteresis``: the loop's width: LuGre's fc and fs, Bouc-Wen's alpha, the plays' weights
  (w_0 takes up the difference, so the centre line stays);
- ``stiffness``: k (the static gain by the inverse factor, and the resonance).

PRESETS lists the base models (the plant's ``preset`` choices); get_preset takes a base and a
perturbation.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field, replace

import numpy as np

from piezo_control.plant.models.bouc_wen import BoucWen
from piezo_control.plant.models.creep import Creep
from piezo_control.plant.models.family import StageModel, model_constants
from piezo_control.plant.models.lugre import LuGreParams
from piezo_control.plant.models.mechanics import Mechanics
from piezo_control.plant.models.prandtl_ishlinskii import PrandtlIshlinskii
from piezo_control.plant.signal_chain import Amplifier, Converter, Sensor, SignalChain


@dataclass(frozen=True)
class Preset:
    """A plant configuration: the physics, the signal chain and how finely to integrate it.

    Parameters
    ----------
    name : str
        The preset's name (a key of PRESETS, with its perturbations).
    model : LuGreParams, BoucWen or PrandtlIshlinskii
        The stage model (piezo_control.plant.models.family).
    chain : SignalChain
        D/A, amplifier, sensor and A/D.
    substeps : int
        Extrapolated sub-steps per 1 ms period (LuGre; 1 for the exact models).
    command_min, command_max : float
        The command range the controller may use [V].
    description : str
        One line for people.

    Attributes
    ----------
    model_constants : numpy.ndarray
        The model as the compiled entry reads it (family.model_constants).
    """

    name: str
    model: StageModel
    chain: SignalChain
    substeps: int  # extrapolated sub-steps per 1 ms period
    command_min: float  # the command range the controller may use [V]
    command_max: float  # [V]
    description: str
    model_constants: np.ndarray = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "model_constants", model_constants(self.model))  # frozen

    def without_chain(self) -> Preset:
        """The same stage with every part of the signal chain off (command = actuator volts)."""
        return replace(self, chain=SignalChain())

    def with_sensor_noise(self, noise_std: float) -> Preset:
        """The same stage with white sensor noise of ``noise_std`` volts.

        Parameters
        ----------
        noise_std : float
            The noise's standard deviation at the sensor's output [V].

        Returns
        -------
        Preset

        Raises
        ------
        ValueError
            The preset has no sensor.
        """
        if self.chain.sensor is None:
            raise ValueError(f"preset {self.name!r} has no sensor to add noise to")
        return replace(
            self, chain=replace(self.chain, sensor=replace(self.chain.sensor, noise_std=noise_std))
        )


PX300_STIFFNESS = 8e4  # [N/m], 0.08 N/um
PX300_TRAVEL = 240e-6  # [m]
PX300_VOLTAGE_RANGE = 150.0  # [V]
PX300_SIGMA0 = 6e4  # [N/m]
PX300_RESONANCE = 170.0  # [Hz]
PX300_AMPLIFIER_GAIN = 10.0  # [V/V]
PX300_SENSOR_GAIN = 41.67e3  # [V/m], 41.67 mV/um

PAPER = Preset(
    name="paper",
    model=LuGreParams(
        sigma0=1e5,
        sigma1=math.sqrt(1e5),
        sigma2=0.4,
        coulomb_force=1.0,
        stiction_force=1.5,
        stribeck_velocity=1e-3,
        mass=1.0,
        force_per_volt=1.0,
    ),
    chain=SignalChain(),
    substeps=2,
    command_min=-10.0,
    command_max=10.0,
    description="paper eq. (1)-(5), Fig. 2 values, no spring, no signal chain",
)

PX300 = Preset(
    name="px300",
    model=LuGreParams(
        sigma0=PX300_SIGMA0,
        sigma1=10.0,
        sigma2=2.0,
        coulomb_force=1.0,
        stiction_force=1.2,
        stribeck_velocity=1e-4,
        mass=(PX300_STIFFNESS + PX300_SIGMA0) / (2.0 * math.pi * PX300_RESONANCE) ** 2,
        force_per_volt=PX300_STIFFNESS * PX300_TRAVEL / PX300_VOLTAGE_RANGE,
        stiffness=PX300_STIFFNESS,
    ),
    chain=SignalChain(
        dac=Converter(bits=16, low=-10.0, high=10.0),
        amplifier=Amplifier(
            gain=PX300_AMPLIFIER_GAIN,
            offset=PX300_VOLTAGE_RANGE / 2.0,
            low=0.0,
            high=PX300_VOLTAGE_RANGE,
        ),
        sensor=Sensor(gain=PX300_SENSOR_GAIN, zero=PX300_TRAVEL / 2.0),
        adc=Converter(bits=12, low=-5.0, high=5.0),
    ),
    substeps=4,
    # The amplifier's 0-150 V maps to +/-7.5 V of command; beyond it the output only saturates.
    command_min=-PX300_VOLTAGE_RANGE / 2.0 / PX300_AMPLIFIER_GAIN,
    command_max=PX300_VOLTAGE_RANGE / 2.0 / PX300_AMPLIFIER_GAIN,
    description="piezosystem jena PX300 with the paper's D/A, amplifier, sensor and A/D",
)

PX300_DAMPING_RATIO = 0.05
PX300_MODE = Mechanics(
    mass=PX300_STIFFNESS / (2.0 * math.pi * PX300_RESONANCE) ** 2,
    force_per_volt=PX300.model.force_per_volt,
    stiffness=PX300_STIFFNESS,
    damping=2.0 * PX300_DAMPING_RATIO * PX300_STIFFNESS / (2.0 * math.pi * PX300_RESONANCE),
)
PX300_THRESHOLDS = tuple(7.5 * i for i in range(1, 10))  # [V]
PX300_PLAY_WEIGHTS = tuple(0.212 * math.exp(-r / 20.0) for r in PX300_THRESHOLDS)
PX300_CREEP = Creep(gains=(0.016, 0.016, 0.016), time_constants=(0.1, 1.0, 10.0))

PX300_BOUC_WEN = replace(
    PX300, name="px300_bouc_wen",
    model=BoucWen(alpha=0.33, beta=1.0 / 45.0, gamma=1.0 / 90.0, mechanics=PX300_MODE),
    substeps=1,  # exact per period: no sub-steps
    description="PX300 as Bouc-Wen hysteresis (Low & Guo 1995) and its 170 Hz mode")
PX300_PI = replace(
    PX300, name="px300_pi",
    model=PrandtlIshlinskii(linear_weight=1.0 - sum(PX300_PLAY_WEIGHTS),
                            weights=PX300_PLAY_WEIGHTS, thresholds=PX300_THRESHOLDS,
                            mechanics=PX300_MODE),
    substeps=1,
    description="PX300 as Prandtl-Ishlinskii hysteresis (Kuhnen & Janocha) and its 170 Hz mode")


def with_creep(preset: Preset, creep: Creep = PX300_CREEP) -> Preset:
    """The preset with ``creep``, K_E divided by its settled gain (the static gain kept).

    Parameters
    ----------
    preset : Preset
        Any of the family's.
    creep : Creep, optional
        PX300's three elements by default.

    Returns
    -------
    Preset
        Named ``<name>_creep``.
    """
    model, gain = preset.model, 1.0 / creep.settled_gain
    if isinstance(model, LuGreParams):
        model = model.with_changes(creep=creep, force_per_volt=model.force_per_volt * gain)
    else:
        mode = replace(model.mechanics, force_per_volt=model.mechanics.force_per_volt * gain)
        model = replace(model, creep=creep, mechanics=mode)
    return replace(preset, name=f"{preset.name}_creep", model=model,
                   description=f"{preset.description}, with creep (1.5 % a decade)")


PERTURBATIONS = ("mass", "gain", "hysteresis", "stiffness")
MODE_FIELDS = {"mass": "mass", "gain": "force_per_volt", "stiffness": "stiffness"}


def perturbed(preset: Preset, quantity: str, percent: float) -> Preset:
    """The preset with ``quantity`` (one of PERTURBATIONS) scaled by 1 + percent / 100.

    Parameters
    ----------
    preset : Preset
        The stage.
    quantity : str
        ``mass``, ``gain``, ``hysteresis`` or ``stiffness`` (see the module docstring).
    percent : float
        The change [%], > -100.

    Returns
    -------
    Preset
        Named ``<name>+<quantity><percent>``.

    Raises
    ------
    ValueError
        An unknown quantity, or a percent that leaves it <= 0.
    """
    if quantity not in PERTURBATIONS:
        raise ValueError(f"unknown perturbation {quantity!r}; known: {', '.join(PERTURBATIONS)}")
    factor, model = 1.0 + percent / 100.0, preset.model
    if not factor > 0.0:
        raise ValueError(f"a perturbation must leave {quantity} > 0, got {percent:+g} %")
    if isinstance(model, LuGreParams):
        names = (("coulomb_force", "stiction_force") if quantity == "hysteresis"
                 else (MODE_FIELDS[quantity],))
        model = model.with_changes(**{name: getattr(model, name) * factor for name in names})
    elif quantity != "hysteresis":
        name = MODE_FIELDS[quantity]
        model = replace(model, mechanics=replace(
            model.mechanics, **{name: getattr(model.mechanics, name) * factor}))
    elif isinstance(model, BoucWen):
        model = replace(model, alpha=model.alpha * factor)
    else:
        weights = tuple(w * factor for w in model.weights)
        model = replace(model, weights=weights,
                        linear_weight=model.centre_slope - sum(weights))
    return replace(preset, name=f"{preset.name}+{quantity}{percent:+g}", model=model,
                   description=f"{preset.description}; {quantity} {percent:+g} %")


BASES = (PAPER, PX300, PX300_BOUC_WEN, PX300_PI,
         *(with_creep(p) for p in (PX300, PX300_BOUC_WEN, PX300_PI)))
PRESETS: dict[str, Preset] = {preset.name: preset for preset in BASES}
PERTURBATION = re.compile(r"(?P<quantity>[a-z]+)(?P<percent>[+-][0-9]+(\.[0-9]*)?)")


def perturbations(text: str) -> tuple[tuple[str, float], ...]:
    """The (quantity, percent) pairs of a perturbation such as ``'mass+20 gain-20'``; '' none.
    ValueError says what is wrong with a malformed one.

    Parameters
    ----------
    text : str
        ``<quantity><+|-><percent>`` words, space-separated.

    Returns
    -------
    tuple of (str, float)
        (quantity, percent [%]) of each word, in order.

    Raises
    ------
    ValueError
        A malformed word, an unknown quantity, one quantity twice, or a percent <= -100.
    """
    pairs: dict[str, float] = {}
    for word in text.split():
        match = PERTURBATION.fullmatch(word)
        if match is None:
            raise ValueError(f"perturbation {word!r} is not <quantity><+|-><percent> (e.g."
                             f" 'mass+20'); quantities: {', '.join(PERTURBATIONS)}")
        quantity, percent = match["quantity"], float(match["percent"])
        if quantity not in PERTURBATIONS:
            raise ValueError(f"unknown perturbation quantity {quantity!r} in {word!r}; known:"
                             f" {', '.join(PERTURBATIONS)}")
        if quantity in pairs:
            raise ValueError(f"perturbation {text!r} scales {quantity} twice")
        if not percent > -100.0:
            raise ValueError(f"perturbation {word!r} must leave {quantity} > 0 (percent > -100)")
        pairs[quantity] = percent
    return tuple(pairs.items())


def get_preset(name: str, perturbation: str = "") -> Preset:
    """The base preset ``name`` of PRESETS with ``perturbation`` applied (see the module).

    Parameters
    ----------
    name : str
        A key of PRESETS, e.g. ``"px300"``.
    perturbation : str, optional
        As :func:`perturbations` reads it; '' (none) by default.

    Returns
    -------
    Preset

    Raises
    ------
    ValueError
        An unknown preset or a malformed perturbation.
    """
    try:
        preset = PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(PRESETS))}") from None
    return perturbed_by(preset, perturbation)


def perturbed_by(preset: Preset, perturbation: str) -> Preset:
    """``preset`` with ``perturbation`` (as :func:`perturbations` reads it) applied."""
    for quantity, percent in perturbations(perturbation):
        preset = perturbed(preset, quantity, percent)
    return preset
