"""The controller's configuration: its parameters, typed (:class:`ControllerConfig`), and
their table (:data:`CONTROLLER_PARAMS`), which the node declares and validates with.

The law is parameter ``mode`` (:class:`Mode`), one choice a law of the registry
(:data:`~piezo_control.control.laws.registry.LAWS`), each law's parameters a section of
:class:`LawsConfig`, gathered from the registry in its order. The layers around the law have a
section each: learning (eq. (L1)-(L5)), feedforward (H1)-(H4), notch (N1), forecast (P1).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from enum import StrEnum

from piezo_control.control.feedforward import FeedforwardConfig
from piezo_control.control.forecast import ForecastConfig
from piezo_control.control.laws.law import LawConfig
from piezo_control.control.laws.registry import LAWS
from piezo_control.control.learning import MEMORY_SAMPLES, LearningConfig
from piezo_control.control.notch import NotchConfig
from piezo_control.numerics.bounds import clamp
from piezo_control.params.config import Config, parameter, section, table
from piezo_control.params.interface import JOINT


class LawChoice(StrEnum):
    """A choice of law, numbered for the compiled step by its place in the registry."""

    @property
    def index(self) -> int:
        """Its number in the compiled step (ControlGains.mode): its law's place in LAWS."""
        return list(type(self)).index(self)


#: The control law (parameter ``mode``): one member a law of LAWS, named by its upper-case
#: name (``Mode.PI``, ``Mode.ADAPTIVE``), valued by its name ("pi", "adaptive").
Mode = LawChoice("Mode", [(law.name.upper(), law.name) for law in LAWS],  # type: ignore[misc]
                 module=__name__)


def _laws_config() -> type[Config]:
    """A frozen Config with each law's section under its name, in the registry's order."""
    cls = dataclasses.make_dataclass(
        "LawsConfig", [(law.name, law.config, section(law.config)) for law in LAWS],
        bases=(Config,), frozen=True)
    cls.__module__ = __name__
    cls.__doc__ = "Each law's parameters, a section under its name (LAWS' order)."
    return cls


LawsConfig = _laws_config()


@dataclass(frozen=True)
class ControllerConfig(Config):
    """Every controller parameter, typed: the law's choice, each law's section (in
    :class:`LawsConfig`), each layer's, and the common parameters.

    Parameters
    ----------
    mode : Mode
        The law that runs.
    laws : LawsConfig
        Each law's parameters, ``laws.pi``, ``laws.adaptive``, ...
    learning, feedforward, notch, forecast
        The layers' sections (eq. (L1)-(L5), (H1)-(H4), (N1), (P1)).
    velocity_cutoff : float
        Corner of the velocity estimate's low-pass [Hz].
    period : float
        Nominal sample period [s].
    displacement_timeout : float
        Watchdog timeout [s].
    start_ramp : float
        Duration of the reference's ramp at a start [s].
    voltage_min, voltage_max : float
        The command's limits [V].
    joint : str
        The joint controlled.

    Build one with :meth:`~piezo_control.params.config.Config.of`; ValueError names a bad value.
    """

    mode: Mode = parameter(  # type: ignore[valid-type]
        Mode.PI, "", "control law: " + ", or ".join(law.summary for law in LAWS))
    laws: LawsConfig = section(LawsConfig)  # type: ignore[valid-type]
    learning: LearningConfig = section(LearningConfig)
    feedforward: FeedforwardConfig = section(FeedforwardConfig)
    notch: NotchConfig = section(NotchConfig)
    forecast: ForecastConfig = section(ForecastConfig)
    velocity_cutoff: float = parameter(
        200.0, "Hz", "low-pass corner of the velocity estimate x2 from displacement differences",
        0.1, 1e5)
    period: float = parameter(0.001, "s", "nominal sample period, used when stamps are missing"
                              " or jump", 1e-6, 1.0, read_only=True)
    displacement_timeout: float = parameter(
        0.1, "s", "watchdog: no displacement for this long and the controller holds 0 V (WARN)",
        1e-3, 60.0, read_only=True)
    start_ramp: float = parameter(
        0.1, "s", "realtime: at a start, a resume and a first reference the law's reference joins"
        " it from the stage's position over this long (quintic); 0: at once", 0.0, 10.0)
    # By default the px300 amplifier's 0..150 V: +/-7.5 V of command around its 75 V offset.
    voltage_min: float = parameter(-7.5, "V", "lowest command ever published", -1e4, 1e4,
                                   read_only=True)
    voltage_max: float = parameter(7.5, "V", "highest command ever published", -1e4, 1e4,
                                   read_only=True)
    joint: str = parameter(JOINT, "", "the joint whose displacement and reference are taken, and"
                           " controller_state's frame_id", read_only=True)
    joints: list[str] = parameter(
        [JOINT], "", "several: a stage of these joints, each its own law and layers (these"
        " parameters), commanded together on voltage_commands (std_msgs/Float64MultiArray), a"
        " controller_state a joint (its frame_id); one: joint alone, as before", read_only=True)
    coupling: list[float] = parameter(
        [1.0], "", "several joints: the stage's static coupling C_hat, row-major (n x n), whose"
        " inverse decouples the references and readings, eq. (D1); [1.0]: none", read_only=True)

    def __post_init__(self) -> None:
        if not self.voltage_min < self.voltage_max:
            raise ValueError(f"voltage_min ({self.voltage_min}) must be below voltage_max"
                             f" ({self.voltage_max})")
        if self.learning.learning_period > MEMORY_SAMPLES * self.period:
            raise ValueError(f"learning_period ({self.learning.learning_period} s) must be at"
                             f" most {MEMORY_SAMPLES} periods ({MEMORY_SAMPLES * self.period} s)")
        if self.mode is Mode.PI and self.feedforward.carries_friction:
            raise ValueError("feedforward lugre needs mode adaptive (PI leaves the loop its"
                             " friction closes undamped); with mode pi use none or hysteresis")
        n = len(self.joints)
        if n > 1 and len(self.coupling) not in (1, n * n):
            raise ValueError(f"coupling must have {n * n} entries (row-major, {n} joints) or be"
                             f" [1.0], got {len(self.coupling)}")
        for name, frequency in (("learning_cutoff", self.learning.learning_cutoff),
                                ("notch_frequency", self.notch.notch_frequency)):
            if frequency >= 0.5 / self.period:
                raise ValueError(f"{name} ({frequency} Hz) must be below the Nyquist frequency"
                                 f" 1/(2 period) = {0.5 / self.period} Hz")

    @property
    def law(self) -> LawConfig:
        """The section of the law that runs (``mode``)."""
        return getattr(self.laws, self.mode.value)

    @property
    def law_sections(self) -> tuple[LawConfig, ...]:
        """Every law's section, in the registry's order."""
        return tuple(getattr(self.laws, law.name) for law in LAWS)

    @property
    def safe_output(self) -> float:
        """What the controller holds when it cannot act: 0 V, or the nearest limit [V]."""
        return clamp(0.0, self.voltage_min, self.voltage_max)


#: The controller node's parameters by name, in the order of the docs' table.
CONTROLLER_PARAMS = table(ControllerConfig)
