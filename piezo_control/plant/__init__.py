"""The simulated stage: its models' equations (:mod:`.models`, a package of its own), the
signal chain (:mod:`.signal_chain`), the stage that steps one of the models behind the chain
(:mod:`.stage`), the presets and their perturbations (:mod:`.presets`), what a preset measures
open loop (:mod:`.characterise`), the load schedule (:mod:`.load_schedule`), and the plant
node's configuration (:mod:`.config`) and runtime (:mod:`.runtime`). Nothing of the
controller's.
"""

from piezo_control.plant.characterise import first_mode, hysteresis_loop, loop_width
from piezo_control.plant.config import PLANT_PARAMS, ClockMode, LockstepStart, PlantConfig
from piezo_control.plant.load_schedule import (
    LoadSteps,
    begun,
    format_load_schedule,
    load_at,
    parse_load_schedule,
)
from piezo_control.plant.presets import (
    PAPER,
    PERTURBATIONS,
    PRESETS,
    PX300,
    PX300_AMPLIFIER_GAIN,
    PX300_MODE,
    PX300_SENSOR_GAIN,
    Preset,
    get_preset,
    perturbations,
    perturbed,
)
from piezo_control.plant.runtime import PlantRuntime
from piezo_control.plant.signal_chain import (
    Amplifier,
    ChainConstants,
    Converter,
    Sensor,
    SignalChain,
    actuator_voltage,
    measurement,
    quantise,
)
from piezo_control.plant.stage import Stage, State, advance, noise_source, plant_step, rest_state

__all__ = [
    "Amplifier", "ChainConstants", "ClockMode", "Converter", "LoadSteps", "LockstepStart",
    "PAPER", "PERTURBATIONS", "PLANT_PARAMS", "PRESETS", "PX300", "PX300_AMPLIFIER_GAIN",
    "PX300_MODE", "PX300_SENSOR_GAIN", "PlantConfig", "PlantRuntime", "Preset", "Sensor",
    "SignalChain", "Stage", "State", "actuator_voltage", "advance", "begun", "first_mode",
    "format_load_schedule", "get_preset", "hysteresis_loop", "load_at", "loop_width",
    "measurement", "noise_source", "parse_load_schedule", "perturbations", "perturbed",
    "plant_step", "quantise", "rest_state",
]
