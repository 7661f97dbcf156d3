"""The controller: the laws (:mod:`.laws`, registered in :data:`LAWS`), the layers around them
(learning, feedforward, notch, forecast), the configuration (:mod:`.config`), the compiled step
(:mod:`.step`) and its gains and state with their array layouts (:mod:`.layout`, written by
:mod:`piezo_control.numerics.packing`), the controller (:mod:`.controller`) and its runtime
(:mod:`.runtime`), the reference buffer. It imports nothing of the simulated plant, of matplotlib or
of scipy.
"""

from piezo_control.control.config import (
    CONTROLLER_PARAMS,
    ControllerConfig,
    LawsConfig,
    Mode,
)
from piezo_control.control.controller import Controller
from piezo_control.control.feedforward import Feedforward, FeedforwardConfig, FeedforwardGains
from piezo_control.control.forecast import ForecastConfig
from piezo_control.control.laws import LAWS, Law, LawConfig, LawSetting
from piezo_control.control.layout import ControlGains, ControllerState, control_gains
from piezo_control.control.learning import Learning, LearningConfig, LearningGains
from piezo_control.control.notch import NotchConfig
from piezo_control.control.reference_buffer import ReferenceBuffer, joint_reference
from piezo_control.control.runtime import ControllerRuntime
from piezo_control.control.step import controller_step, forecast_commands, state_values

__all__ = [
    "CONTROLLER_PARAMS", "LAWS", "ControlGains", "Controller", "ControllerConfig",
    "ControllerRuntime", "ControllerState", "Feedforward", "FeedforwardConfig",
    "FeedforwardGains", "ForecastConfig", "Law", "LawConfig", "LawSetting", "LawsConfig",
    "Learning", "LearningConfig", "LearningGains", "Mode", "NotchConfig",
    "ReferenceBuffer", "control_gains", "controller_step", "forecast_commands",
    "joint_reference", "state_values",
]
