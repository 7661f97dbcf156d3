"""Plant presets: the paper's simulation model and the PX300 experimental stage.

``paper``: eq. (1)-(5) exactly with the values under Fig. 2 of the paper (which are Table I of
Canudas de Wit et al., 1995). No spring, no signal chain: the command is the actuator voltage.

``px300``: the piezosystem jena PX300 of Section IV, calibrated from its data sheet:

- travel 0-240 um over 0-150 V and stiffness 0.08 N/um: k = 8e4 N/m and
  K_E = k * 240 um / 150 V = 0.128 N/V (the static centre line of the loop spans the range);
- hysteresis: in sliding the friction force is about fc, so a quasi-static loop is 2 fc / k wide;
  fc = 1.0 N gives 25 um, 10.4 % of the range, and fs = 1.2 N widens it at the reversals
  (measured by the tests: about 12 % for a full-range 1 Hz sine);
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
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from piezo_sim.lugre import LuGreParams
from piezo_sim.signal_chain import Amplifier, Converter, Sensor, SignalChain


@dataclass(frozen=True)
class Preset:
    """A plant configuration: the physics, the signal chain and how finely to integrate it."""

    name: str
    lugre: LuGreParams
    chain: SignalChain
    substeps: int  # extrapolated sub-steps per 1 ms period
    command_min: float  # the command range the controller may use [V]
    command_max: float  # [V]
    description: str

    def without_chain(self) -> Preset:
        """The same stage with every part of the signal chain off (command = actuator volts)."""
        return replace(self, chain=SignalChain())

    def with_sensor_noise(self, noise_std: float) -> Preset:
        """The same stage with white sensor noise of ``noise_std`` volts."""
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
    lugre=LuGreParams(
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
    lugre=LuGreParams(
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

PRESETS: dict[str, Preset] = {preset.name: preset for preset in (PAPER, PX300)}


def get_preset(name: str) -> Preset:
    try:
        return PRESETS[name]
    except KeyError:
        raise ValueError(f"unknown preset {name!r}; known: {', '.join(sorted(PRESETS))}") from None
