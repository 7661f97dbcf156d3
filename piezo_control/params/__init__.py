"""Parameters: the spec of every tunable number (:mod:`.spec`), the typed configurations built
from them (:mod:`.config`), the interface contract (:mod:`.interface`: the joint, the topics,
their types and depths) and the package's parameter files (:mod:`.files`).

Every node's table is gathered in :mod:`.tables`, imported only where it is needed (the tools
that write the docs): it imports each node's room, the simulated plant's too, and the
controller imports this package without the plant.
"""

from piezo_control.params.config import Config, parameter, section, table
from piezo_control.params.files import (
    check_params_file,
    config_file,
    config_parameters,
    params_files,
)
from piezo_control.params.interface import (
    CLOCK,
    CONTROLLER_STATE,
    DIAGNOSTICS,
    DISPLACEMENT,
    INPUT_DEPTH,
    JOINT,
    LOOP_TOPICS,
    PER_SAMPLE_TOPICS,
    REALTIME_STREAM_DEPTH,
    REFERENCE,
    STATE_FIELDS,
    STREAM_DEPTH,
    TOPIC_TYPES,
    VOLTAGE_COMMAND,
    VOLTAGE_COMMAND_FORECAST,
)
from piezo_control.params.spec import BIG, ParamSpec, Value, defaults, validated

__all__ = [
    "BIG", "CLOCK", "CONTROLLER_STATE", "Config", "DIAGNOSTICS", "DISPLACEMENT", "INPUT_DEPTH",
    "JOINT", "LOOP_TOPICS", "PER_SAMPLE_TOPICS", "ParamSpec", "REALTIME_STREAM_DEPTH",
    "REFERENCE", "STATE_FIELDS", "STREAM_DEPTH", "TOPIC_TYPES", "VOLTAGE_COMMAND",
    "VOLTAGE_COMMAND_FORECAST", "Value", "check_params_file", "config_file",
    "config_parameters", "defaults", "parameter", "params_files", "section", "table",
    "validated",
]
