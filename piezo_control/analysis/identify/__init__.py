"""Identification from an open-loop record (`piezo identify`): the control model eq. (10)
(:mod:`.dynamics`, on x2 and x2' from :mod:`.signals`), the hysteresis feedforward eq. (H1)-(H2)
(:mod:`.hysteresis`) and the friction feedforward eq. (H3)-(H4) (:mod:`.friction`), each on the
section of an identification record made for it (:mod:`.sections`, :mod:`.record`), written as
the controller's parameter file (:mod:`.parameter_file`), which holds only what the controller
takes (:mod:`.acceptance`). scipy and yaml are imported inside the functions that use them.
"""

from piezo_control.analysis.identify.acceptance import ParameterSet, parameter_set
from piezo_control.analysis.identify.dynamics import Identification, fit
from piezo_control.analysis.identify.friction import LuGreFit, fit_lugre
from piezo_control.analysis.identify.hysteresis import HysteresisFit, fit_hysteresis, play_outputs
from piezo_control.analysis.identify.parameter_file import write_parameter_file
from piezo_control.analysis.identify.record import (
    CommandedSamples,
    RecordFit,
    commanded_samples,
    fit_record,
)
from piezo_control.analysis.identify.sections import RecordSection, record_sections
from piezo_control.analysis.identify.signals import DEFAULT_WINDOW, steady_samples

__all__ = [
    "DEFAULT_WINDOW", "CommandedSamples", "HysteresisFit", "Identification", "LuGreFit",
    "ParameterSet", "RecordFit", "RecordSection", "commanded_samples", "fit", "fit_hysteresis",
    "fit_lugre", "fit_record", "parameter_set", "play_outputs", "record_sections",
    "steady_samples", "write_parameter_file",
]
