"""Stages drawn at random from the model family, for designing and checking `piezo tune`.

:func:`draw_stage` draws, from a seed, a stage of px300's signal chain (16-bit D/A, amplifier of
gain 10 at 75 V, 41.67 mV/um sensor, 12-bit A/D) whose physics is one of the family's
(piezo_control.plant.models.family):

- the hysteresis model: LuGre, Bouc-Wen or Prandtl-Ishlinskii, with creep or without;
- the first mode 120-400 Hz (log-uniform), its damping ratio 0.02-0.2 (log-uniform);
- the static gain 0.6-1.4 x px300's (K_E);
- the hysteresis loop 5-25 % of the range (the model's width scaled from its preset's);
- white sensor noise of 0-1 mV.

The sensor is zeroed where the stage rests at 0 V of command (mid-travel), as on px300.

Two sets of seeds, kept apart: DESIGN_SEEDS are the ones every design rule of
piezo_control.tuning was chosen on (with px300, px300_bouc_wen and px300_pi); HELD_OUT_SEEDS
are looked at only by the test of the tuned tracking (test/test_tune_held_out.py); FRESH_SEEDS
only by the figures of docs/tuning.md, once a design is done (no test, no choice).
"""

from __future__ import annotations

import math
import random
from dataclasses import replace

from piezo_control.plant.models.lugre import LuGreParams
from piezo_control.plant.presets import (
    PX300,
    PX300_BOUC_WEN,
    PX300_PI,
    PX300_SENSOR_GAIN,
    Preset,
    perturbed,
    with_creep,
)

DESIGN_SEEDS = tuple(range(12))  # the design rules were chosen on these
HELD_OUT_SEEDS = tuple(range(1000, 1006))  # no design choice looked at these
FRESH_SEEDS = tuple(range(3000, 3006))  # nor at these, nor any test

MODE_RANGE = (120.0, 400.0)  # [Hz], first mode
DAMPING_RANGE = (0.02, 0.2)  # damping ratio of the first mode
GAIN_RANGE = (0.6, 1.4)  # static gain over px300's
HYSTERESIS_RANGE = (0.05, 0.25)  # loop width over the range
NOISE_RANGE = (0.0, 1e-3)  # [V] sensor noise
# The loop width of each base preset (piezo_control.plant.characterise, docs/control.md).
BASE_LOOP = {"lugre": (PX300, 0.113), "bouc_wen": (PX300_BOUC_WEN, 0.120),
             "prandtl_ishlinskii": (PX300_PI, 0.120)}


def _log_uniform(draw: random.Random, low: float, high: float) -> float:
    return math.exp(draw.uniform(math.log(low), math.log(high)))


def _with_mode(preset: Preset, frequency: float, damping: float) -> Preset:
    """The preset with its first mode at ``frequency`` [Hz], damping ratio ``damping``: LuGre's
    small-signal stiffness is k + sigma0, its damping sigma1 + sigma2 (px300's 5:1 split);
    the other models' mode is their Mechanics."""
    wn = 2.0 * math.pi * frequency
    model = preset.model
    if isinstance(model, LuGreParams):
        stiffness = model.stiffness + model.sigma0
        mass = stiffness / wn**2
        total = 2.0 * damping * math.sqrt(stiffness * mass)
        model = model.with_changes(mass=mass, sigma1=total * 5.0 / 6.0, sigma2=total / 6.0)
    else:
        mode = model.mechanics
        mass = mode.stiffness / wn**2
        model = replace(model, mechanics=replace(
            mode, mass=mass, damping=2.0 * damping * math.sqrt(mode.stiffness * mass)))
    return replace(preset, model=model)


def zeroed(preset: Preset) -> Preset:
    """The preset with its sensor zeroed where the stage rests at 0 V of command."""
    from piezo_control.plant.stage import rest_state

    chain = replace(preset.chain, sensor=replace(preset.chain.sensor, zero=0.0))
    rest = rest_state(preset.model_constants, chain.constants, 0.0)[0]
    return replace(preset, chain=replace(chain, sensor=replace(chain.sensor, zero=rest)))


def draw_stage(seed: int) -> Preset:
    """A stage of the family drawn from ``seed`` (the module's ranges), named ``random<seed>``.

    Parameters
    ----------
    seed : int
        The draw's seed: one stage for each.

    Returns
    -------
    Preset
        px300's signal chain, the drawn physics, the sensor zeroed at 0 V of command.
    """
    draw = random.Random(seed)
    kind = draw.choice(sorted(BASE_LOOP))
    creep = draw.random() < 0.5
    frequency = _log_uniform(draw, *MODE_RANGE)
    damping = _log_uniform(draw, *DAMPING_RANGE)
    gain = draw.uniform(*GAIN_RANGE)
    loop = draw.uniform(*HYSTERESIS_RANGE)
    noise = draw.uniform(*NOISE_RANGE)
    base, base_loop = BASE_LOOP[kind]
    preset = perturbed(base, "hysteresis", 100.0 * (loop / base_loop - 1.0))
    preset = perturbed(preset, "gain", 100.0 * (gain - 1.0))
    preset = _with_mode(preset, frequency, damping)
    if creep:
        preset = with_creep(preset)
    preset = zeroed(preset).with_sensor_noise(noise)
    return replace(preset, name=f"random{seed}", description=(
        f"{kind}{' + creep' if creep else ''}, mode {frequency:.0f} Hz at {damping:.3f},"
        f" gain x{gain:.2f}, loop {loop:.1%} of the range,"
        f" noise {noise * 1e3:.2f} mV ({noise / PX300_SENSOR_GAIN * 1e9:.1f} nm)"))
