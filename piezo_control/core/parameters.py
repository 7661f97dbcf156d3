"""Parameter tables: name, default, unit, range and description of every tunable number.

The nodes build their ROS parameter descriptors from these tables and the core validates with
them, so a value refused by ``ros2 param set`` is refused offline with the same reason.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from typing import Any

Value = float | int | str | bool


@dataclass(frozen=True)
class ParamSpec:
    name: str
    default: Value
    unit: str
    description: str
    low: float | None = None
    high: float | None = None
    choices: tuple[str, ...] | None = None
    read_only: bool = False

    @property
    def kind(self) -> type:
        return type(self.default)

    def describe(self) -> str:
        """Description with unit and range, as shown by ``ros2 param describe``."""
        text = self.description
        if self.unit:
            text += f" [{self.unit}]"
        if self.choices:
            text += f"; one of {', '.join(self.choices)}"
        if self.low is not None or self.high is not None:
            low = "-inf" if self.low is None else f"{self.low:g}"
            high = "inf" if self.high is None else f"{self.high:g}"
            text += f"; range [{low}, {high}]"
        return text

    def validate(self, value: Any) -> Value:
        """The value as stored, or ValueError saying why it is refused."""
        kind = self.kind
        if kind is float and isinstance(value, int) and not isinstance(value, bool):
            value = float(value)
        if kind is int and isinstance(value, float) and value.is_integer():
            value = int(value)
        if not isinstance(value, kind) or (kind is not bool and isinstance(value, bool)):
            raise ValueError(f"{self.name} must be a {kind.__name__}, got {type(value).__name__}")
        if self.choices is not None and value not in self.choices:
            raise ValueError(f"{self.name} must be one of {', '.join(self.choices)}, got {value!r}")
        if kind in (float, int):
            if not math.isfinite(value):
                raise ValueError(f"{self.name} must be finite, got {value}")
            if self.low is not None and value < self.low:
                raise ValueError(f"{self.name} must be >= {self.low:g} {self.unit}, got {value:g}")
            if self.high is not None and value > self.high:
                raise ValueError(f"{self.name} must be <= {self.high:g} {self.unit}, got {value:g}")
        return value


def spec_table(specs: Iterable[ParamSpec]) -> dict[str, ParamSpec]:
    return {spec.name: spec for spec in specs}


def validated(
    table: Mapping[str, ParamSpec], changes: Mapping[str, Any], allow_read_only: bool = False
) -> dict[str, Value]:
    """Validate a whole set of changes; one bad value refuses them all (atomic set)."""
    clean: dict[str, Value] = {}
    for name, value in changes.items():
        spec = table.get(name)
        if spec is None:
            raise ValueError(f"unknown parameter {name!r}")
        if spec.read_only and not allow_read_only:
            raise ValueError(f"{name} is read-only: it is fixed when the node starts")
        clean[name] = spec.validate(value)
    return clean


def defaults(table: Mapping[str, ParamSpec]) -> dict[str, Value]:
    return {name: spec.default for name, spec in table.items()}


_BIG = 1e12  # ranges wide enough for any plausible SI gain, finite so NaN/inf stay excluded

CONTROLLER_PARAMS = spec_table(
    [
        ParamSpec(
            "mode",
            "pi",
            "",
            "control law: PI, or the adaptive law eq. (15)-(17)",
            choices=("pi", "adaptive"),
        ),
        ParamSpec("kp", 0.0, "V/m", "PI proportional gain", 0.0, _BIG),
        ParamSpec("ki", 0.0, "V/(m s)", "PI integral gain", 0.0, _BIG),
        ParamSpec("k1", 11.0, "1/s", "adaptive law error gain k1, eq. (12), (15)", 1e-6, 1e6),
        ParamSpec("k2", 110.0, "1/s", "adaptive law error gain k2, eq. (15)", 1e-6, 1e6),
        ParamSpec("beta_k", 0.0, "1/(s^2 V^2)", "adaptation rate of KE_hat, eq. (16)", 0.0, _BIG),
        ParamSpec(
            "beta_0", 0.0, "1/s^2", "adaptation rate of theta0_hat (friction), eq. (17)", 0.0, _BIG
        ),
        ParamSpec(
            "beta_1",
            0.0,
            "1/(m^2 s^2)",
            "adaptation rate of theta1_hat (stiffness), eq. (17)",
            0.0,
            _BIG,
        ),
        ParamSpec(
            "beta_2", 0.0, "1/m^2", "adaptation rate of theta2_hat (viscous), eq. (17)", 0.0, _BIG
        ),
        ParamSpec(
            "beta_3", 0.0, "1/s^2", "adaptation rate of theta3_hat (load), eq. (17)", 0.0, _BIG
        ),
        ParamSpec(
            "ke_initial", 1.0, "m/(s^2 V)", "initial KE_hat = K_E/m per command volt", 1e-12, _BIG
        ),
        ParamSpec("theta0_initial", 0.0, "m/s^2", "initial theta0_hat = sigma0 h / m", -_BIG, _BIG),
        ParamSpec("theta1_initial", 0.0, "1/s^2", "initial theta1_hat = k / m", -_BIG, _BIG),
        ParamSpec("theta2_initial", 0.0, "1/s", "initial theta2_hat = sigma2 / m", -_BIG, _BIG),
        ParamSpec("theta3_initial", 0.0, "m/s^2", "initial theta3_hat = F_L / m", -_BIG, _BIG),
        ParamSpec(
            "ke_min", 1e-3, "m/(s^2 V)", "projection: KE_hat never falls below this", 1e-12, _BIG
        ),
        ParamSpec("ke_max", 1e9, "m/(s^2 V)", "projection: KE_hat never exceeds this", 1e-12, _BIG),
        ParamSpec(
            "theta_bound",
            1e9,
            "SI of each theta",
            "projection: |theta_i_hat| <= theta_bound * max(1, |theta_i_initial|)",
            0.0,
            _BIG,
        ),
        ParamSpec(
            "leakage",
            0.0,
            "1/s",
            "sigma-modification of eq. (17): theta_i_hat' -= leakage (theta_i_hat -"
            " theta_i_initial); 0 is the law as printed",
            0.0,
            1e3,
        ),
        ParamSpec(
            "regressor",
            "measured",
            "",
            "regressor of eq. (15), (17): measured (x1, x2, as printed) or desired (xm, xm')",
            choices=("measured", "desired"),
        ),
        ParamSpec(
            "sgn_width",
            0.0,
            "m/s",
            "sgn(x2) smoothing: x2/sgn_width saturated at +/-1; 0 is the pure sign",
            0.0,
            1e3,
        ),
        ParamSpec("dead_zone", 0.0, "m", "no adaptation while |z1| is below this", 0.0, 1.0),
        ParamSpec(
            "velocity_cutoff",
            200.0,
            "Hz",
            "low-pass corner of the velocity estimate x2 from displacement differences",
            0.1,
            1e5,
        ),
        ParamSpec(
            "period",
            0.001,
            "s",
            "nominal sample period, used when stamps are missing or jump",
            1e-6,
            1.0,
            read_only=True,
        ),
        ParamSpec(
            "displacement_timeout",
            0.1,
            "s",
            "watchdog: no displacement for this long and the controller holds 0 V (WARN)",
            1e-3,
            60.0,
            read_only=True,
        ),
        ParamSpec(
            "voltage_min", -10.0, "V", "lowest command ever published", -1e4, 1e4, read_only=True
        ),
        ParamSpec(
            "voltage_max", 10.0, "V", "highest command ever published", -1e4, 1e4, read_only=True
        ),
    ]
)
