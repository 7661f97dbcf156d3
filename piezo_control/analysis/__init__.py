"""Offline work on runs: the closed loop without ROS (:mod:`.simulation`: the same stage and
controller the nodes run, one compiled kernel over the samples), the tracking metrics
(:mod:`.metrics`), the report of recorded runs (:mod:`.run_report`: a table and figures), the
identification of eq. (10) and of the feedforwards from an open-loop record (:mod:`.identify`),
and frequency responses (:mod:`.frequency_response`: eq. (F1)-(F2)).

The names of ``__all__`` are imported from their modules on first use (PEP 562,
:mod:`piezo_control.lazy_exports`): the metrics load no compiled loop, plant or controller.
matplotlib and scipy are imported inside the functions that plot or fit. The two Markdown
tables keep their modules' names: ``run_report.markdown_table`` (metrics) and
``frequency_response.markdown_table`` (responses).
"""

from __future__ import annotations

from piezo_control.lazy_exports import lazy_exports

__all__, __getattr__, __dir__ = lazy_exports(__name__, {
    "frequency_response": ("ClosedLoopResponse", "FrequencyResponse", "Resonance", "bode_figure",
                           "closed_loop_response", "estimate", "identify_resonance"),
    "identify": ("DEFAULT_WINDOW", "HysteresisFit", "Identification", "LuGreFit", "RecordFit",
                 "RecordSection", "fit", "fit_hysteresis", "fit_lugre", "fit_record",
                 "play_outputs", "record_sections", "write_parameter_file"),
    "metrics": ("Edge", "Metrics", "integral_abs", "max_abs", "recovery_time", "rms",
                "square_edges", "tracking_metrics", "window"),
    "run_report": ("COLUMN_WIDTH", "FIGURE_DPI", "FIGURE_HEIGHT", "MICRO", "Analysed", "analyse",
                   "envelope", "figure", "late_share"),
    "simulation": ("Run", "Scenario", "open_loop_run", "simulate", "simulate_batch"),
}, globals())
