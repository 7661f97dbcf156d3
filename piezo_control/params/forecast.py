"""The command forecast's parameters (eq. (P1), piezo_control.control.forecast): how far ahead
and how often, shared by the nodes that forecast their commands (the controller its law's, the
excitation its program's). Here, beside the other parameter specs, so that the references (the
excitation's configuration) take them without importing the controller.
"""

from __future__ import annotations

from dataclasses import dataclass

from piezo_control.params.config import Config, parameter


@dataclass(frozen=True)
class ForecastConfig(Config):
    """The forecast's parameters: how far ahead [s], how often [s]."""

    forecast_horizon: float = parameter(
        0.03, "s", "realtime: how far ahead a forecast (voltage_command_forecast, eq. (P1))"
        " predicts the commands; the plant steps on them while a command is late. 0: none",
        0.0, 0.1)
    forecast_period: float = parameter(
        0.01, "s", "realtime: a forecast follows the first command at least this long after the"
        " last forecast's (each is a message); 0: every command", 0.0, 1.0)

    def __post_init__(self) -> None:
        if 0.0 < self.forecast_horizon <= self.forecast_period:
            raise ValueError(f"forecast_horizon ({self.forecast_horizon} s) must be longer than"
                             f" forecast_period ({self.forecast_period} s): a command late just"
                             " before the next forecast needs the last one to reach it")

    def samples(self, period: float) -> int:
        """N of eq. (P1): the forecast's commands at sample period ``period`` [s]."""
        return round(self.forecast_horizon / period)

    def due(self, stamp_ns: int, last_ns: int | None, period: float) -> bool:
        """Whether the command answering the sample ``stamp_ns`` [ns] is followed by a forecast,
        the last one having followed the sample ``last_ns`` (None: none yet), at sample period
        ``period`` [s]: ``forecast_period`` since it, less half a period of jitter."""
        return last_ns is None or not 0 <= stamp_ns - last_ns < (
            self.forecast_period - 0.5 * period) * 1e9


class ForecastSchedule:
    """Which commands a forecast follows (:meth:`ForecastConfig.due`), and its commands'
    offsets: what the controller and the excitation share.

    Parameters
    ----------
    period : float
        The sample period [s].
    """

    def __init__(self, period: float) -> None:
        self.period = period
        self.last_ns: int | None = None  # the stamp of the last sample a forecast followed

    def due(self, config: ForecastConfig, stamp_ns: int) -> bool:
        """Whether a forecast follows the command answering the sample ``stamp_ns`` [ns]
        (:meth:`ForecastConfig.due` after ``last_ns``); nothing remembered."""
        return config.due(stamp_ns, self.last_ns, self.period)

    def offsets(self, config: ForecastConfig, stamp_ns: int) -> list[int] | None:
        """If a forecast follows the command answering the sample ``stamp_ns`` [ns] (then
        remembered as the last), its commands' times after that sample [ns]; else None (also
        with no forecast configured)."""
        count = config.samples(self.period)
        if count == 0 or not self.due(config, stamp_ns):
            return None
        self.last_ns = stamp_ns
        period_ns = round(self.period * 1e9)
        return [period_ns * (j + 1) for j in range(count)]
