"""The experiment's signal chain, paper Section IV: D/A, amplifier, capacitive sensor, A/D.

Each part is optional (``None`` in :class:`SignalChain` switches it off). The conversions are
compiled scalar functions (:mod:`piezo_control.numerics.jit`) on :class:`ChainConstants`, the chain
as one tuple of floats and switches; the dataclasses below validate, name and hold them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import NamedTuple

from piezo_control.numerics.bounds import clamp
from piezo_control.numerics.jit import compiled


@compiled
def quantise(volts: float, low: float, high: float, lsb: float) -> float:
    """An ideal uniform converter: clamp to [low, high] and round to the nearest code.

    Parameters
    ----------
    volts : float
        The input [V].
    low, high : float
        The range [V].
    lsb : float
        The quantisation step [V].

    Returns
    -------
    float
        The nearest code's voltage [V].
    """
    code = math.floor((clamp(volts, low, high) - low) / lsb + 0.5)
    return low + code * lsb


@compiled
def amplify(volts: float, gain: float, offset: float, low: float, high: float) -> float:
    """A voltage amplifier: gain * volts + offset, clamped to the actuator's [low, high].

    Parameters
    ----------
    volts : float
        The input [V].
    gain : float
        [V/V].
    offset : float
        [V].
    low, high : float
        The actuator's range [V].

    Returns
    -------
    float
        The output [V].
    """
    return clamp(gain * volts + offset, low, high)


@dataclass(frozen=True)
class Converter:
    """An ideal uniform converter of ``bits`` bits over [low, high] volts (D/A or A/D).

    Parameters
    ----------
    bits : int
        Its resolution.
    low, high : float
        Its range [V].

    Attributes
    ----------
    lsb : float
        The quantisation step (high - low) / (2^bits - 1) [V].
    """

    bits: int
    low: float  # [V]
    high: float  # [V]
    lsb: float = field(init=False, repr=False, compare=False)  # quantisation step [V]

    def __post_init__(self) -> None:
        object.__setattr__(self, "lsb", (self.high - self.low) / (2**self.bits - 1))  # frozen

    def convert(self, volts: float) -> float:
        """Clamp to the range and round to the nearest code (:func:`quantise`): volts [V] in,
        the code's voltage [V] out."""
        return quantise(volts, self.low, self.high, self.lsb)


@dataclass(frozen=True)
class Amplifier:
    """Voltage amplifier: out = gain * in + offset, clamped to the actuator's [low, high] volts.

    Parameters
    ----------
    gain : float
        [V/V].
    offset : float
        [V].
    low, high : float
        The actuator's range [V].
    """

    gain: float  # [V/V]
    offset: float  # [V]
    low: float  # [V]
    high: float  # [V]

    def amplify(self, volts: float) -> float:
        """The output [V] for ``volts`` [V] in (:func:`amplify`)."""
        return amplify(volts, self.gain, self.offset, self.low, self.high)


@dataclass(frozen=True)
class Sensor:
    """Displacement sensor: out = gain (x - zero) [V], plus white noise of ``noise_std`` volts.

    Parameters
    ----------
    gain : float
        [V/m].
    zero : float
        The absolute displacement read as 0 [m].
    noise_std : float, optional
        The white noise's standard deviation [V]; 0 by default.
    """

    gain: float  # [V/m]
    zero: float  # absolute displacement read as 0 [m]
    noise_std: float = 0.0  # [V]


class ChainConstants(NamedTuple):
    """The chain as the compiled functions read it; a part that is off has ``*_on`` False
    (and its values are not read).

    Parameters
    ----------
    dac_on, amplifier_on, sensor_on, adc_on : bool
        Whether each part is there.
    dac_low, dac_high, dac_lsb, adc_low, adc_high, adc_lsb : float
        The converters' ranges and steps [V] (:class:`Converter`).
    amplifier_gain, amplifier_offset, amplifier_low, amplifier_high : float
        :class:`Amplifier`'s: [V/V], [V], [V], [V].
    sensor_gain, sensor_zero, noise_std : float
        :class:`Sensor`'s: [V/m], [m], [V].
    """

    dac_on: bool
    dac_low: float  # [V]
    dac_high: float  # [V]
    dac_lsb: float  # [V]
    amplifier_on: bool
    amplifier_gain: float  # [V/V]
    amplifier_offset: float  # [V]
    amplifier_low: float  # [V]
    amplifier_high: float  # [V]
    sensor_on: bool
    sensor_gain: float  # [V/m]
    sensor_zero: float  # [m]
    noise_std: float  # [V]
    adc_on: bool
    adc_low: float  # [V]
    adc_high: float  # [V]
    adc_lsb: float  # [V]


@compiled
def actuator_voltage(chain: ChainConstants, command: float) -> float:
    """Voltage at the piezo [V] for a command [V] (D/A output when the D/A is on).

    Parameters
    ----------
    chain : ChainConstants
        The chain.
    command : float
        The controller's command [V].

    Returns
    -------
    float
        The actuator voltage u [V].
    """
    volts = command
    if chain.dac_on:
        volts = quantise(volts, chain.dac_low, chain.dac_high, chain.dac_lsb)
    if chain.amplifier_on:
        volts = amplify(volts, chain.amplifier_gain, chain.amplifier_offset,
                        chain.amplifier_low, chain.amplifier_high)
    return volts


@compiled
def sensor_volts(chain: ChainConstants, x: float, noise: float) -> float:
    """Sensor output [V] at absolute displacement x [m]; ``noise`` is a unit normal draw.

    Parameters
    ----------
    chain : ChainConstants
        The chain.
    x : float
        The absolute displacement [m].
    noise : float
        A unit normal draw (scaled by noise_std).

    Returns
    -------
    float
        The sensor's output [V]; x itself [m] without a sensor.
    """
    if not chain.sensor_on:
        return x
    return chain.sensor_gain * (x - chain.sensor_zero) + chain.noise_std * noise


@compiled
def measurement(chain: ChainConstants, x: float, noise: float) -> float:
    """Displacement as the controller reads it [m], from the sensor's zero.

    Parameters
    ----------
    chain : ChainConstants
        The chain.
    x : float
        The absolute displacement [m].
    noise : float
        A unit normal draw (scaled by noise_std).

    Returns
    -------
    float
        The A/D's reading in metres [m].
    """
    volts = sensor_volts(chain, x, noise)
    if chain.adc_on:
        volts = quantise(volts, chain.adc_low, chain.adc_high, chain.adc_lsb)
    return volts / chain.sensor_gain if chain.sensor_on else volts


@dataclass(frozen=True)
class SignalChain:
    """D/A -> amplifier -> stage -> sensor -> A/D; the controller reads metres, commands volts.

    Parameters
    ----------
    dac, adc : Converter or None, optional
        The D/A and the A/D; None (the default) switches one off.
    amplifier : Amplifier or None, optional
        None (the default): the command is the actuator voltage.
    sensor : Sensor or None, optional
        None (the default): the reading is the displacement itself [m].

    Attributes
    ----------
    constants : ChainConstants
        The chain as the compiled functions read it.
    """

    dac: Converter | None = None
    amplifier: Amplifier | None = None
    sensor: Sensor | None = None
    adc: Converter | None = None
    constants: ChainConstants = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        dac, amplifier, sensor, adc = self.dac, self.amplifier, self.sensor, self.adc
        off = (0.0, 0.0, 1.0)  # a converter that is off: never read
        dac_values = off if dac is None else (dac.low, dac.high, dac.lsb)
        amplifier_values = ((0.0, 0.0, 0.0, 0.0) if amplifier is None else
                            (amplifier.gain, amplifier.offset, amplifier.low, amplifier.high))
        sensor_values = (1.0, 0.0, 0.0) if sensor is None else (
            sensor.gain, sensor.zero, sensor.noise_std)
        adc_values = off if adc is None else (adc.low, adc.high, adc.lsb)
        object.__setattr__(self, "constants", ChainConstants(  # the dataclass is frozen
            dac is not None, *map(float, dac_values),
            amplifier is not None, *map(float, amplifier_values),
            sensor is not None, *map(float, sensor_values),
            adc is not None, *map(float, adc_values)))

    def actuator_voltage(self, command: float) -> float:
        """Voltage at the piezo [V] for a command [V] (D/A output when the D/A is on)."""
        return actuator_voltage(self.constants, command)

    def sensor_volts(self, x: float, noise: float = 0.0) -> float:
        """Sensor output [V] at absolute displacement x [m]; ``noise`` is a unit normal draw."""
        return sensor_volts(self.constants, x, noise)

    def measurement(self, x: float, noise: float = 0.0) -> float:
        """Displacement as the controller reads it [m], from the sensor's zero."""
        return measurement(self.constants, x, noise)

    @property
    def sensor_zero(self) -> float:
        """The absolute displacement read as 0 [m] (0 without a sensor)."""
        return 0.0 if self.sensor is None else self.sensor.zero

    @property
    def noisy(self) -> bool:
        """Whether the sensor adds noise."""
        return self.sensor is not None and self.sensor.noise_std > 0.0
