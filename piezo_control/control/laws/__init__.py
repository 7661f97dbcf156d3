"""The control laws of the paper, Section III, each a module: its parameters and typed
configuration (a :class:`LawConfig`), its gains and state (NamedTuples), its compiled per-sample
command and its bumpless transfer, gathered in its :class:`Law`. :data:`LAWS`
(:mod:`.registry`) registers them; :mod:`piezo_control.control.controller` runs the law that
``mode`` names.

Conventions: x1 is the measured displacement [m] (from the sensor's zero), x2 its velocity
[m/s], u the command [V] the controller publishes.
"""

from piezo_control.control.laws.adaptive import (
    ADAPTIVE,
    AdaptiveConfig,
    AdaptiveGains,
    AdaptiveState,
    AdaptiveTerms,
    Estimates,
    Regressor,
    adaptive_command,
)
from piezo_control.control.laws.law import Law, LawConfig, LawSetting
from piezo_control.control.laws.pi import PI, PIConfig, PIGains, PIState, pi_command
from piezo_control.control.laws.registry import LAWS, LawGains, LawStates, law_command

__all__ = [
    "ADAPTIVE", "LAWS", "PI", "AdaptiveConfig", "AdaptiveGains", "AdaptiveState",
    "AdaptiveTerms", "Estimates", "Law", "LawConfig", "LawGains", "LawSetting", "LawStates",
    "PIConfig", "PIGains", "PIState", "Regressor", "adaptive_command", "law_command",
    "pi_command",
]
