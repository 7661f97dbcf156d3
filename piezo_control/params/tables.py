"""Every node's parameter table in one place, in the order the docs list them
(tools/param_tables.py writes docs/interface.md from it). Each table lives in its node's room.
"""

from __future__ import annotations

from piezo_control.bags.config import RECORDER_PARAMS
from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.params.spec import ParamSpec
from piezo_control.plant.config import PLANT_PARAMS
from piezo_control.references.config import EXCITATION_PARAMS, REFERENCE_PARAMS

# Each node's table, in the order the docs list them.
NODE_PARAMS: dict[str, dict[str, ParamSpec]] = {
    "plant": PLANT_PARAMS, "reference_generator": REFERENCE_PARAMS,
    "controller": CONTROLLER_PARAMS, "recorder": RECORDER_PARAMS,
    "excitation": EXCITATION_PARAMS,
}
