"""The experiment's signal chain, paper Section IV: D/A, amplifier, capacitive sensor, A/D.

Each part is optional (``None`` in :class:`SignalChain` switches it off). Functions take an array
namespace ``xp`` like :mod:`piezo_sim.lugre`, so scalars and numpy batches share the code.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from piezo_sim.lugre import SCALAR


@dataclass(frozen=True)
class Converter:
    """An ideal uniform converter of ``bits`` bits over [low, high] volts (D/A or A/D)."""

    bits: int
    low: float  # [V]
    high: float  # [V]
    # Quantisation step [V], on the 1 kHz path: computed once, not per conversion. (Not a
    # cached property: writing to the instance's __dict__ makes every attribute lookup slower.)
    lsb: float = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "lsb", (self.high - self.low) / (2**self.bits - 1))  # frozen

    def convert(self, volts: Any, xp: Any = SCALAR) -> Any:
        """Clamp to the range and round to the nearest code."""
        code = xp.floor((xp.clip(volts, self.low, self.high) - self.low) / self.lsb + 0.5)
        return self.low + code * self.lsb


@dataclass(frozen=True)
class Amplifier:
    """Voltage amplifier: out = gain * in + offset, clamped to the actuator's [low, high] volts."""

    gain: float  # [V/V]
    offset: float  # [V]
    low: float  # [V]
    high: float  # [V]

    def amplify(self, volts: Any, xp: Any = SCALAR) -> Any:
        return xp.clip(self.gain * volts + self.offset, self.low, self.high)


@dataclass(frozen=True)
class Sensor:
    """Displacement sensor: out = gain (x - zero) [V], plus white noise of ``noise_std`` volts."""

    gain: float  # [V/m]
    zero: float  # absolute displacement read as 0 [m]
    noise_std: float = 0.0  # [V]


@dataclass(frozen=True)
class SignalChain:
    """D/A -> amplifier -> stage -> sensor -> A/D; the controller reads metres, commands volts."""

    dac: Converter | None = None
    amplifier: Amplifier | None = None
    sensor: Sensor | None = None
    adc: Converter | None = None

    def actuator_voltage(self, command: Any, xp: Any = SCALAR) -> Any:
        """Voltage at the piezo [V] for a command [V] (D/A output when the D/A is on)."""
        volts = command if self.dac is None else self.dac.convert(command, xp)
        return volts if self.amplifier is None else self.amplifier.amplify(volts, xp)

    def sensor_volts(self, x: Any, noise: Any = 0.0) -> Any:
        """Sensor output [V] at absolute displacement x [m]; ``noise`` is a unit normal draw."""
        if self.sensor is None:
            return x
        return self.sensor.gain * (x - self.sensor.zero) + self.sensor.noise_std * noise

    def measurement(self, x: Any, noise: Any = 0.0, xp: Any = SCALAR) -> Any:
        """Displacement as the controller reads it [m], from the sensor's zero."""
        volts = self.sensor_volts(x, noise)
        if self.adc is not None:
            volts = self.adc.convert(volts, xp)
        return volts if self.sensor is None else volts / self.sensor.gain

    @property
    def sensor_zero(self) -> float:
        return 0.0 if self.sensor is None else self.sensor.zero

    @property
    def noisy(self) -> bool:
        return self.sensor is not None and self.sensor.noise_std > 0.0
