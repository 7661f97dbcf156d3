"""What the nodes do with bad input and dead peers, without ROS: the controller's checks of each
displacement sample (:mod:`.displacement`), the plant's command input and the forecasts it
takes from the controller (:mod:`.command_input`), the watchdogs (:mod:`.watchdog`), the
diagnostics reports (:mod:`.diagnostics`), a second publisher of a node's topic
(:mod:`.publishers`). Nothing of the simulated plant's: the controller imports this.
"""

from piezo_control.safety.command_input import (
    LOST_AFTER,
    MIN_STEPS,
    STALE_WARN,
    CommandInput,
    Contents,
    ForecastInput,
)
from piezo_control.safety.diagnostics import (
    ERROR,
    OK,
    WARN,
    Log,
    Report,
    SinceReport,
    rate_report,
)
from piezo_control.safety.displacement import (
    DROP_HINTS,
    DROP_REASONS,
    DUPLICATE,
    EMPTY,
    HEALTHY_SAMPLES,
    MALFORMED,
    MAX_GAP_PERIODS,
    NON_FINITE,
    OUT_OF_ORDER,
    WRONG_JOINT,
    DisplacementChecks,
    DropLog,
    joint_value,
)
from piezo_control.safety.watchdog import (
    Watchdog,
    watched_report,
)

__all__ = [
    "CommandInput", "Contents", "DROP_HINTS", "DROP_REASONS", "DUPLICATE",
    "DisplacementChecks", "DropLog", "EMPTY", "ERROR", "ForecastInput", "HEALTHY_SAMPLES",
    "LOST_AFTER", "Log", "MALFORMED", "MAX_GAP_PERIODS", "MIN_STEPS", "NON_FINITE", "OK",
    "OUT_OF_ORDER", "Report", "STALE_WARN", "SinceReport", "WARN", "WRONG_JOINT", "Watchdog",
    "joint_value", "rate_report", "watched_report",
]
