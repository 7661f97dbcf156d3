"""The family of stage models behind one compiled entry (piezo_control.plant.stage.plant_step).

Each model is a frozen dataclass of its own module, with its equations and sources:

- ``LUGRE``: LuGre friction in the mechanics, the paper's eq. (1)-(7)
  (piezo_control.plant.models.lugre);
- ``BOUC_WEN``: Bouc-Wen hysteresis on the voltage, then one mode
  (piezo_control.plant.models.bouc_wen);
- ``PRANDTL_ISHLINSKII``: play operators on the voltage, then one mode
  (piezo_control.plant.models.prandtl_ishlinskii);

each optionally with creep (piezo_control.plant.models.creep). numba needs one static type for all
of them, so a model reaches the compiled code as one float64 vector of ``SIZE``
(:func:`model_constants`, layout below; the fields a kind does not use are 0) and its state as one
tuple of ``STATE_SIZE`` floats:

    state = (x [m], v [m/s], z, u [V], c_1, c_2, c_3 [V], p_1 .. p_9 [V])

z is LuGre's bristle deflection [m] or Bouc-Wen's h [V]; u the actuator voltage of the last
period (the rate-independent operators change on its jumps); c_i the creep elements; p_i the
plays. A kind leaves the entries it does not use unchanged.
"""

from __future__ import annotations

import numpy as np

from piezo_control.plant.models.bouc_wen import BoucWen
from piezo_control.plant.models.creep import CREEP_ELEMENTS, NO_CREEP
from piezo_control.plant.models.lugre import LuGreConstants, LuGreParams
from piezo_control.plant.models.prandtl_ishlinskii import PLAYS, PrandtlIshlinskii

StageModel = LuGreParams | BoucWen | PrandtlIshlinskii

LUGRE, BOUC_WEN, PRANDTL_ISHLINSKII = 0, 1, 2  # the vector's KIND

# The constants vector: where each part starts.
KIND = 0
LUGRE_FIELDS = 1  # LuGreConstants' 13 fields, in order
MECHANICS = LUGRE_FIELDS + len(LuGreConstants._fields)  # m, K_E, k, c of .mechanics
HYSTERESIS = MECHANICS + 4  # Bouc-Wen: alpha, beta, gamma; PI: w_0, w_1..w_9, r_1..r_9
CREEP = HYSTERESIS + 1 + 2 * PLAYS  # g_1..g_3, then tau_1..tau_3
SIZE = CREEP + 2 * CREEP_ELEMENTS

# The state tuple.
X, V, Z, INPUT, CREEP_STATE = 0, 1, 2, 3, 4
PLAY_STATE = CREEP_STATE + CREEP_ELEMENTS
STATE_SIZE = PLAY_STATE + PLAYS


def model_constants(model: StageModel) -> np.ndarray:
    """The model as the compiled entry reads it (read-only).

    Parameters
    ----------
    model : LuGreParams, BoucWen or PrandtlIshlinskii
        The stage model (SI units).

    Returns
    -------
    numpy.ndarray
        The float64 vector of ``SIZE`` laid out above, not writeable.
    """
    vector = np.zeros(SIZE)
    if isinstance(model, LuGreParams):
        vector[KIND] = LUGRE
        vector[LUGRE_FIELDS:MECHANICS] = model.constants
    else:
        m = model.mechanics
        vector[MECHANICS:HYSTERESIS] = m.mass, m.force_per_volt, m.stiffness, m.damping
        if isinstance(model, BoucWen):
            vector[KIND] = BOUC_WEN
            vector[HYSTERESIS:HYSTERESIS + 3] = model.alpha, model.beta, model.gamma
        else:
            vector[KIND] = PRANDTL_ISHLINSKII
            vector[HYSTERESIS:CREEP] = (model.linear_weight, *model.weights, *model.thresholds)
    creep = model.creep or NO_CREEP
    vector[CREEP:SIZE] = (*creep.gains, *creep.time_constants)
    vector.flags.writeable = False
    return vector
