"""The reference sources: the waveforms with their exact derivatives and the reference point
the laws take (:mod:`.waveforms`), the reference generator's runtime (:mod:`.runtime`), the
open-loop excitation program `piezo identify` fits (:mod:`.excitation`), and both nodes'
configurations (:mod:`.config`). Nothing of the simulated plant's: the controller imports this.
"""

from piezo_control.references.config import (
    EXCITATION_PARAMS,
    REFERENCE_PARAMS,
    ExcitationConfig,
    ReferenceConfig,
)
from piezo_control.references.excitation import (
    DEFAULT_AMPLITUDE,
    IDENTIFICATION,
    REST,
    ExcitationRuntime,
    Section,
    dynamics_command,
    program_commands,
    program_duration,
)
from piezo_control.references.runtime import ReferenceRuntime
from piezo_control.references.waveforms import (
    BAND_WAVEFORMS,
    DEFAULT_EDGE_TIME,
    WAVEFORMS,
    ReferencePoint,
    Waveform,
    WaveShape,
    approached,
    extrapolated,
    interpolated,
    reference_point,
    smoothstep,
    smoothstep_integral,
)

__all__ = [
    "BAND_WAVEFORMS", "DEFAULT_AMPLITUDE", "DEFAULT_EDGE_TIME", "EXCITATION_PARAMS",
    "ExcitationConfig", "ExcitationRuntime", "IDENTIFICATION", "REFERENCE_PARAMS", "REST",
    "ReferenceConfig", "ReferencePoint", "ReferenceRuntime", "Section", "WAVEFORMS",
    "WaveShape", "Waveform", "approached", "dynamics_command", "extrapolated", "interpolated",
    "program_commands", "program_duration", "reference_point", "smoothstep",
    "smoothstep_integral",
]
