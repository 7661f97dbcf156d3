"""A Scenario as the nodes' parameters: those that rebuild its plant, controller and waveform
(a lockstep session's and a real-time run's), what of them may change between two runs of the
same processes, and a lockstep session's launch parameters.
"""

from __future__ import annotations

from typing import Any

from piezo_control.analysis.simulation import Scenario
from piezo_control.control.config import CONTROLLER_PARAMS
from piezo_control.params.spec import ParamSpec
from piezo_control.plant.config import PlantConfig
from piezo_control.plant.load_schedule import format_load_schedule


def plant_parameters(scenario: Scenario) -> dict[str, Any]:
    """The plant parameters that rebuild ``scenario``'s plant.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        The plant's parameters by name, with rate and those of :func:`plant_run_parameters`.

    Raises
    ------
    ValueError
        The scenario's preset is changed in ways no plant parameter expresses.
    """
    preset = scenario.preset
    sensor = preset.chain.sensor
    values: dict[str, Any] = {"preset": preset.name, "signal_chain": sensor is not None,
                              "sensor_noise": sensor.noise_std if sensor is not None else 0.0}
    if PlantConfig.of(values).model() != preset:
        raise ValueError(f"preset {preset.name!r} is changed in ways plant parameters cannot"
                         " express (only signal_chain and sensor_noise)")
    return {**values, "rate": 1.0 / scenario.period, **plant_run_parameters(scenario)}


def plant_run_parameters(scenario: Scenario) -> dict[str, Any]:
    """What may change between two runs of one plant process.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        seed, load_schedule and lockstep_duration.
    """
    return {"seed": scenario.seed,
            "load_schedule": format_load_schedule(scenario.load_steps),
            "lockstep_duration": scenario.duration}


def reference_parameters(scenario: Scenario) -> dict[str, Any]:
    """The reference generator's waveform parameters of ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        waveform, amplitude, offset, frequency and edge_time.
    """
    wave = scenario.waveform
    return {"waveform": wave.kind, "amplitude": wave.amplitude, "offset": wave.offset,
            "frequency": wave.frequency, "edge_time": wave.edge_time}


def controller_parameters(scenario: Scenario) -> dict[str, Any]:
    """Every controller parameter of ``scenario``: its own values over the defaults, typed.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to value
        Each controller parameter by name, as its declared type.

    Raises
    ------
    ValueError
        The scenario has no controller (an open loop).
    """
    if scenario.controller is None:
        raise ValueError("nodes run closed loops: the scenario needs a controller")
    values = {name: spec.default for name, spec in CONTROLLER_PARAMS.items()}
    values.update(scenario.controller, period=scenario.period)
    return {name: typed(CONTROLLER_PARAMS[name], value) for name, value in values.items()}


def typed(spec: ParamSpec, value: Any) -> Any:
    """``value`` as the parameter's declared type (a service refuses 100 for a double).

    Parameters
    ----------
    spec : ParamSpec
        The parameter.
    value : object
        A value of it.

    Returns
    -------
    object
        A float for an int given to a float parameter, else ``value``.
    """
    return float(value) if spec.kind is float and isinstance(value, int) else value


def node_parameters(scenario: Scenario) -> dict[str, dict[str, Any]]:
    """The launch parameters of a lockstep session whose first run is ``scenario``.

    Parameters
    ----------
    scenario : Scenario
        The run.

    Returns
    -------
    dict of str to dict
        Each node's parameters by node name.
    """
    sim_time = {"use_sim_time": True}
    return {
        "plant": {**plant_parameters(scenario), "clock_mode": "lockstep",
                  "lockstep_start": "on_request",
                  "lockstep_subscribers": 2},  # the controller and the recorder
        "controller": {**controller_parameters(scenario), **sim_time},
        "reference_generator": {**reference_parameters(scenario),
                                "rate": 1.0 / scenario.period, **sim_time},
    }
