"""The stage models' equations, one module each: LuGre friction and the equation of motion
(:mod:`.lugre`, the paper's eq. (1)-(7)), Bouc-Wen and Prandtl-Ishlinskii hysteresis driving one
mode (:mod:`.bouc_wen`, :mod:`.prandtl_ishlinskii`, :mod:`.mechanics`), creep (:mod:`.creep`),
and the family behind one compiled entry (:mod:`.family`: the constants vector and the state
tuple every model reaches the compiled code as).
"""

from piezo_control.plant.models.bouc_wen import BoucWen, hysteresis_after
from piezo_control.plant.models.creep import CREEP_ELEMENTS, NO_CREEP, Creep, creep_element
from piezo_control.plant.models.family import (
    BOUC_WEN,
    CREEP,
    CREEP_STATE,
    HYSTERESIS,
    INPUT,
    KIND,
    LUGRE,
    LUGRE_FIELDS,
    MECHANICS,
    PLAY_STATE,
    PRANDTL_ISHLINSKII,
    STATE_SIZE,
    StageModel,
    V,
    X,
    Z,
    model_constants,
)
from piezo_control.plant.models.lugre import (
    LuGreConstants,
    LuGreParams,
    StepConstants,
    applied_force,
    constants_of_row,
    derivatives,
    friction_force,
    frozen_step,
    frozen_terms,
    implicit_step,
    step_constants,
    stribeck_h,
)
from piezo_control.plant.models.mechanics import Mechanics, mode_step
from piezo_control.plant.models.prandtl_ishlinskii import PLAYS, PrandtlIshlinskii, play

__all__ = [
    "BOUC_WEN", "BoucWen", "CREEP", "CREEP_ELEMENTS", "CREEP_STATE", "Creep", "HYSTERESIS",
    "INPUT", "KIND", "LUGRE", "LUGRE_FIELDS", "LuGreConstants", "LuGreParams", "MECHANICS",
    "Mechanics", "NO_CREEP", "PLAYS", "PLAY_STATE", "PRANDTL_ISHLINSKII", "PrandtlIshlinskii",
    "STATE_SIZE", "StageModel", "StepConstants", "V", "X", "Z", "applied_force",
    "constants_of_row", "creep_element", "derivatives", "friction_force", "frozen_step",
    "frozen_terms", "hysteresis_after", "implicit_step", "mode_step", "model_constants", "play",
    "step_constants", "stribeck_h",
]
