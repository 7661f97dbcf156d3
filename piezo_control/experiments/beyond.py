"""Beyond the paper: the tracking table of docs/control.md, from the offline core.

RMS error of each controller layer (PI with the hysteresis feedforward, adaptive with the LuGre
friction feedforward, each with the learning) on each reference, over the last second of a
run, with one configuration on every stage: config/px300_demo.yaml's, each layer switched on
or off over it.
`piezo bench control` prints it for every stage model; `piezo reproduce` adds px300's rows to
its report.
"""

from __future__ import annotations

from dataclasses import replace

from piezo_control.analysis.metrics import rms, window
from piezo_control.analysis.simulation import Scenario, simulate, simulate_batch
from piezo_control.params.files import config_parameters
from piezo_control.plant.presets import PERTURBATIONS, PRESETS, Preset, get_preset
from piezo_control.references.waveforms import Waveform

DURATION = 13.0  # [s]: 12 s of learning, the error taken over the last one
REFERENCES = {
    "sine +/-50 um 1 Hz": Waveform("sine", 50e-6, 0.0, 1.0),
    "sine +/-5 um 1 Hz": Waveform("sine", 5e-6, 0.0, 1.0),
    "square 0-50 um 1 Hz": Waveform("square", 25e-6, 25e-6, 1.0, 0.01),
    "triangle +/-50 um 10 Hz": Waveform("triangle", 50e-6, 0.0, 10.0, 0.01),
}
# [m] the RMS error the best layer is to stay within, in REFERENCES' order
TARGETS = (50e-9, 50e-9, 250e-9, 250e-9)
_OFF = {"feedforward": "none", "learning": "none"}
# PI's layers as tuned for its slower loop: the demo's learning filter, Q and gain are set to
# the adaptive loop's resonance (config/px300_demo.yaml), which PI's loop does not have, and
# PI's feedforward works best one sample ahead.
_PI = {"mode": "pi", "feedforward_lead": 1e-3, "learning_gain": 1.0, "learning_cutoff": 100.0,
       "learning_filter_frequency": 0.0}
LAYERS = {  # over the demo's controller parameters
    "pi": {**_PI, **_OFF},
    "pi + feedforward": {**_PI, **_OFF, "feedforward": "hysteresis"},
    "pi + learning": {**_PI, **_OFF, "learning": "repetitive"},
    "pi + feedforward + learning": {**_PI, "feedforward": "hysteresis",
                                    "learning": "repetitive"},
    "adaptive": {"mode": "adaptive", **_OFF},
    "adaptive + feedforward": {"mode": "adaptive", **_OFF, "feedforward": "lugre"},
    "adaptive + learning": {"mode": "adaptive", **_OFF, "learning": "repetitive"},
    "adaptive + feedforward + learning": {"mode": "adaptive", "feedforward": "lugre",
                                          "learning": "repetitive"},
}
# PI with three times its gains behind a notch at the mode (config/px300_pi_notch.yaml).
PI_NOTCH = "pi, gains x3 behind a notch"
# The adaptive law with the gains of the first offline sweep, before the velocity filter was
# raised for the learning and k2 moved (config/px300_demo.yaml says why): the table's baseline.
SWEEP_GAINS = "adaptive, k2 100, velocity_cutoff 100 Hz"
_SWEEP = {"k2": 100.0, "velocity_cutoff": 100.0}
SKIPPED = ("paper",)  # the paper's own stage: other units and gains than the px300 family


def stages(names: list[str] | None = None) -> list[tuple[str, str]]:
    """The stages of the table.

    Parameters
    ----------
    names : list of str, optional
        Stages as 'PRESET' or 'PRESET:PERTURBATION' ('px300', 'px300:mass+20'). Without them:
        every preset but SKIPPED, and px300 with each quantity of PERTURBATIONS +/-20 %.

    Returns
    -------
    list of (str, str)
        (preset, perturbation) pairs; the perturbation is "" for none.
    """
    if names:
        return [(name.partition(":")[0], name.partition(":")[2]) for name in names]
    return ([(name, "") for name in PRESETS if name not in SKIPPED]
            + [("px300", f"{q}{sign}20") for q in PERTURBATIONS for sign in "+-"])


def layer_parameters(layer: str) -> dict[str, object]:
    """A layer's controller parameters over the demo's (config/px300_demo.yaml).

    Besides the layer's own values, the demo's values of what the other layers change: layers
    set one after the other on a running controller each give their row.

    Parameters
    ----------
    layer : str
        A key of LAYERS, PI_NOTCH (config/px300_pi_notch.yaml's gains and notch) or SWEEP_GAINS
        (the adaptive law alone with the earlier gains).

    Returns
    -------
    dict of str to object
        Controller parameter names and values, to set over the demo's.
    """
    demo = config_parameters("px300_demo.yaml", "controller")
    notched = config_parameters("px300_pi_notch.yaml", "controller")
    changed = {name for values in (*LAYERS.values(), _SWEEP, notched) for name in values}
    restored = {name: demo[name] for name in changed if name in demo}
    if layer == SWEEP_GAINS:
        return {**restored, "mode": "adaptive", **_OFF, **_SWEEP}
    if layer == PI_NOTCH:
        return {**restored, **_PI, **notched}
    return {**restored, **LAYERS[layer]}


def rms_error(preset: str, perturbation: str, controller: dict, waveform: Waveform,
              duration: float = DURATION) -> float:
    """The tracking error of one offline run from rest.

    Parameters
    ----------
    preset, perturbation : str
        The stage (piezo_control.plant.presets.get_preset); perturbation "" for none.
    controller : dict
        The controller's parameters.
    waveform : Waveform
        The reference.
    duration : float
        Simulated time [s].

    Returns
    -------
    float
        RMS of reference - measured displacement [m] over the run's last second.
    """
    run = simulate(Scenario(get_preset(preset, perturbation), controller, waveform, duration))
    tail = window(run.time, duration - 1.0 - 1e-9)
    return rms(run.reference[tail] - run.displacement[tail])


def rms_errors(presets: list[Preset], controller: dict, waveform: Waveform,
               duration: float = DURATION) -> list[float]:
    """:func:`rms_error` of each stage, those integrated alike (one signal chain, sub-steps and
    command range) as one batch of loops (simulate_batch: a share of them a core, each loop
    equal to its own run to the bit).

    Parameters
    ----------
    presets : list of Preset
        The stages.
    controller : dict
        The controller's parameters.
    waveform : Waveform
        The reference.
    duration : float
        Simulated time [s].

    Returns
    -------
    list of float
        RMS of reference - measured displacement [m] over each run's last second, in the
        order of ``presets``.
    """
    groups: dict[tuple, list[int]] = {}
    for i, preset in enumerate(presets):
        alike = (preset.chain, preset.substeps, preset.command_min, preset.command_max)
        groups.setdefault(alike, []).append(i)
    errors = [0.0] * len(presets)
    for members in groups.values():
        first = presets[members[0]]  # the batch's stages differ only in their model
        run = simulate_batch([Scenario(replace(first, model=presets[i].model), controller,
                                       waveform, duration) for i in members])
        tail = window(run.time, duration - 1.0 - 1e-9)
        for column, i in enumerate(members):
            errors[i] = rms(run.reference[tail, column] - run.displacement[tail, column])
    return errors


def table(stage_names: list[str] | None = None, layers: list[str] | None = None,
          duration: float = DURATION) -> list[dict[str, object]]:
    """The tracking table: each layer on each stage, offline, over the demo's configuration.

    Parameters
    ----------
    stage_names : list of str, optional
        The stages, as :func:`stages` takes them (default all).
    layers : list of str, optional
        The layers, as :func:`layer_parameters` takes them (default every layer of LAYERS,
        PI_NOTCH and SWEEP_GAINS).
    duration : float
        Simulated time of each run [s]; the error is taken over its last second.

    Returns
    -------
    list of dict
        A row per stage and layer: "stage", "controller" (the layer) and "REFERENCE [nm]", the
        RMS error on each reference of REFERENCES to 0.1 nm.
    """
    demo = config_parameters("px300_demo.yaml", "controller")
    controllers = {layer: {**demo, **layer_parameters(layer)}
                   for layer in layers or [*LAYERS, PI_NOTCH, SWEEP_GAINS]}
    pairs = stages(stage_names)
    presets = [get_preset(preset, perturbation) for preset, perturbation in pairs]
    errors = {(layer, reference): rms_errors(presets, controller, waveform, duration)
              for layer, controller in controllers.items()
              for reference, waveform in REFERENCES.items()}
    return [{"stage": f"{preset} {perturbation}".strip(), "controller": layer,
             **{f"{reference} [nm]": round(errors[layer, reference][i] * 1e9, 1)
                for reference in REFERENCES}}
            for i, (preset, perturbation) in enumerate(pairs) for layer in controllers]


def markdown(rows: list[dict[str, object]]) -> list[str]:
    """Rows of :func:`table` as a markdown table, the targets first.

    Parameters
    ----------
    rows : list of dict
        The rows of one stage.

    Returns
    -------
    list of str
        The table's lines.
    """
    head = ["| controller | " + " | ".join(REFERENCES) + " |", "|---" * 5 + "|",
            "| target | " + " | ".join(f"<= {t * 1e9:.0f}" for t in TARGETS) + " |"]
    return head + [f"| {row['controller']} | "
                   + " | ".join(f"{row[f'{r} [nm]']:g}" for r in REFERENCES) + " |"
                   for row in rows]
