"""Offline work on runs: the closed loop without ROS (:mod:`.simulation`: the same stage and
controller the nodes run, one compiled kernel over the samples), the tracking metrics
(:mod:`.metrics`), the report of recorded runs (:mod:`.run_report`: a table and figures), the
identification of eq. (10) and of the feedforwards from an open-loop record (:mod:`.identify`),
and frequency responses (:mod:`.frequency_response`: eq. (F1)-(F2)).

matplotlib and scipy are imported inside the functions that plot or fit, so importing this
loads neither. The two Markdown tables keep their modules' names:
``run_report.markdown_table`` (metrics) and ``frequency_response.markdown_table``
(responses).
"""

from piezo_control.analysis.frequency_response import (
    ClosedLoopResponse,
    FrequencyResponse,
    Resonance,
    bode_figure,
    closed_loop_response,
    estimate,
    identify_resonance,
)
from piezo_control.analysis.identify import (
    DEFAULT_WINDOW,
    HysteresisFit,
    Identification,
    LuGreFit,
    RecordFit,
    RecordSection,
    fit,
    fit_hysteresis,
    fit_lugre,
    fit_record,
    play_outputs,
    record_sections,
    write_parameter_file,
)
from piezo_control.analysis.metrics import (
    Edge,
    Metrics,
    integral_abs,
    max_abs,
    recovery_time,
    rms,
    square_edges,
    tracking_metrics,
    window,
)
from piezo_control.analysis.run_report import (
    COLUMN_WIDTH,
    FIGURE_DPI,
    FIGURE_HEIGHT,
    MICRO,
    Analysed,
    analyse,
    envelope,
    figure,
    late_share,
)
from piezo_control.analysis.simulation import (
    Run,
    Scenario,
    open_loop_run,
    simulate,
    simulate_batch,
)

__all__ = [
    "Analysed", "COLUMN_WIDTH", "ClosedLoopResponse", "DEFAULT_WINDOW", "Edge", "FIGURE_DPI",
    "FIGURE_HEIGHT", "FrequencyResponse", "HysteresisFit", "Identification", "LuGreFit",
    "MICRO", "Metrics", "RecordFit", "RecordSection", "Resonance", "Run", "Scenario", "analyse",
    "bode_figure", "closed_loop_response", "envelope", "estimate", "figure", "fit",
    "fit_hysteresis", "fit_lugre", "fit_record", "identify_resonance", "integral_abs",
    "late_share", "max_abs", "open_loop_run", "play_outputs", "record_sections",
    "recovery_time", "rms", "simulate", "simulate_batch", "square_edges", "tracking_metrics",
    "window", "write_parameter_file",
]
