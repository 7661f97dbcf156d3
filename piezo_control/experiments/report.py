"""report.md of `piezo reproduce`: PI against adaptive per case, targets, figures, all metrics,
and beyond the paper the controller's layers (piezo_control.experiments.beyond)."""

from __future__ import annotations

import json
import math
import os
import platform
import time
from pathlib import Path

from piezo_control.analysis.run_report import MICRO, figure, markdown_table
from piezo_control.experiments.beyond import markdown, table
from piezo_control.experiments.reproduction import CONFIGURATIONS, Outcome


def _pairs(outcomes: list[Outcome], configuration: str) -> list[tuple[Outcome, Outcome]]:
    """(PI, adaptive) twins of one configuration: same waveform, amplitude, frequency, load."""
    closed = [o for o in outcomes if o.case.configuration == configuration
             and o.analysed is not None]

    def key(o: Outcome) -> tuple:
        w = o.case.waveform
        return (w.kind, w.amplitude, w.frequency, o.case.load_steps)

    pi = {key(o): o for o in closed if o.case.controller == "pi"}
    return [(pi[key(o)], o) for o in closed if o.case.controller == "adaptive" and key(o) in pi]


def _label(o: Outcome) -> str:
    w = o.case.waveform
    if w.kind == "square":
        text = f"square 0-{2 * w.amplitude * MICRO:g} um {w.frequency:g} Hz"
    else:
        text = f"sine +/-{w.amplitude * MICRO:g} um {w.frequency:g} Hz"
    return text + (f", {o.case.load_force:g} N load" if o.case.load_steps else "")


def _ratio(pi: float, adaptive: float) -> str:
    return "-" if adaptive == 0 or math.isnan(adaptive) else f"{pi / adaptive:.1f}x"


def comparison_table(pairs: list[tuple[Outcome, Outcome]]) -> str:
    """PI against adaptive, a row per case.

    Parameters
    ----------
    pairs : list of (Outcome, Outcome)
        (PI, adaptive) twins of one configuration, both analysed.

    Returns
    -------
    str
        A markdown table: each twin's RMS and maximum error [um], their ratio, and the adaptive
        RMS error as a share of the amplitude.
    """
    lines = ["| case | figs | PI RMS [um] | adaptive RMS [um] | PI / adaptive | PI max [um] "
             "| adaptive max [um] | adaptive RMS / amplitude |", "|" + "---|" * 8]
    for pi, ad in pairs:
        p, a = pi.analysed.metrics, ad.analysed.metrics
        amplitude = ad.case.waveform.amplitude
        lines.append(
            f"| {_label(ad)} | {pi.case.figure}/{ad.case.figure} | {p.rms_error * MICRO:.3f} "
            f"| {a.rms_error * MICRO:.3f} | {_ratio(p.rms_error, a.rms_error)} "
            f"| {p.max_error * MICRO:.3f} | {a.max_error * MICRO:.3f} "
            f"| {100 * a.rms_error / amplitude:.2f} % |")
    return "\n".join(lines)


def targets(pairs: list[tuple[Outcome, Outcome]]) -> list[str]:
    """The reproduction's targets (docs/reproduction.md), each with its figure and whether it
    is met.

    Parameters
    ----------
    pairs : list of (Outcome, Outcome)
        (PI, adaptive) twins of one configuration, both analysed.

    Returns
    -------
    list of str
        A markdown list item per target a twin has: the sine's RMS share, each square's ratio
        of PI to adaptive, the load step's recovery.
    """
    lines = []
    for pi, ad in pairs:
        w, a, p = ad.case.waveform, ad.analysed.metrics, pi.analysed.metrics
        if w.kind == "sine" and w.amplitude == 50e-6 and w.frequency == 1.0:
            share = a.rms_error / w.amplitude
            lines.append(f"- Sine +/-50 um at 1 Hz, adaptive RMS <= 1 % of the amplitude: "
                         f"{100 * share:.2f} % ({a.rms_error * MICRO:.3f} um): "
                         + ("met" if share <= 0.01 else f"missed by {100 * share - 1:.2f} points"))
        if w.kind == "square":
            ratio = p.rms_error / a.rms_error
            lines.append(f"- {_label(ad)}: adaptive at least 3x lower RMS than PI: "
                         f"{ratio:.1f}x: " + ("met" if ratio >= 3 else "missed"))
        if ad.case.load_steps:
            recovery = ad.extra["load_recovery_time"]
            text = "never within the level" if math.isnan(recovery) else f"{1e3 * recovery:.0f} ms"
            pi_recovery = pi.extra["load_recovery_time"]
            lines.append(f"- 10 N load step: adaptive back within 2 % of the span in 200 ms: "
                         f"{text}: " + ("met" if recovery <= 0.2 else "missed")
                         + (" (PI: never)" if math.isnan(pi_recovery)
                            else f" (PI: {1e3 * pi_recovery:.0f} ms)"))
    return lines


def write_report(outcomes: list[Outcome], out: Path, mode: str, started: float) -> Path:
    """DIR/report.md and its figures (DIR/figures/).

    Parameters
    ----------
    outcomes : list of Outcome
        Every case, in case order (:func:`piezo_control.experiments.reproduction.reproduce`).
    out : Path
        DIR, holding identification.json.
    mode : str
        How the cases ran ("offline", or the node runner's description), for the report.
    started : float
        time.monotonic() at the command's start, for the run time the report states (figures
        included).

    Returns
    -------
    Path
        The report's path.
    """
    figures = out / "figures"
    figures.mkdir(exist_ok=True)
    identified = json.loads((out / "identification.json").read_text())
    lines = [
        "# Reproduction of Shieh et al. (2006), Figs. 2, 5, 7-10",
        "",
        "",  # the run time is known only once the figures are drawn: filled in below
        "",
        "## Identification (eq. (10), open-loop triangle + chirp)",
        "",
        f"KE = {identified['ke']:.4g} m/(s^2 V), theta0 = {identified['theta0']:.4g} m/s^2,"
        f" theta1 = {identified['theta1']:.4g} 1/s^2, theta2 = {identified['theta2']:.4g} 1/s,"
        f" theta3 = {identified['theta3']:.4g} m/s^2; displacement fit RMS"
        f" {identified['fit_rms'] * MICRO:.2f} um, free-run RMS"
        f" {identified['simulation_rms'] * MICRO:.2f} um. These seed the adaptive controller"
        " (identified.yaml).",
    ]
    failed = [o for o in outcomes if o.failure is not None]
    if failed:  # said first: the tables below lack these cases
        lines += ["", "## Cases that failed (not in the tables below)", "",
                  *(f"- `{o.case.name}`: {o.failure}" for o in failed)]
    analysed = [o for o in outcomes if o.analysed is not None]
    opened = [o for o in analysed if o.case.controller == "open_loop"]
    if opened:
        png = figure([o.analysed for o in opened], figures / "fig2_fig5_open_loop.png",
                     "Open loop: Fig. 2 (paper model, 5 V 1 Hz) and Fig. 5 (px300, 1 Hz)")
        lines += ["", "## Open loop (Figs. 2 and 5)", "", f"![open loop]({png.relative_to(out)})"]
    for configuration in sorted({o.case.configuration for o in outcomes} - {"-"},
                                key=CONFIGURATIONS.index):
        pairs = _pairs(outcomes, configuration)
        lines += ["", f"## Configuration `{configuration}`: PI against adaptive", "",
                  comparison_table(pairs), "", "Targets:", "", *targets(pairs), ""]
        for pi, ad in pairs:
            name = ad.case.name.replace("_adaptive", "")
            png = figure([pi.analysed, ad.analysed], figures / f"{name}.png",
                         f"{configuration}: {_label(ad)} (PI left, adaptive right)")
            lines.append(f"![{name}]({png.relative_to(out)})")
        lines += ["", "All metrics:", "",
                  markdown_table([o.analysed for o in analysed
                                  if o.case.configuration == configuration])]
    lines += ["", "## Beyond the paper: the controller's layers", "",
              "RMS error [nm] on px300 over the last second of 13 s (12 s of learning), the"
              " offline core with config/px300_demo.yaml; docs/control.md has every stage"
              " model (`piezo bench control`).", "", *markdown(table(["px300"]))]
    lines[2] = (f"Produced by `piezo reproduce` ({mode}) in {time.monotonic() - started:.0f} s"
                f" on {platform.node()} ({os.cpu_count()} cores, Python"
                f" {platform.python_version()}). Plant: the px300 preset with D/A, amplifier,"
                " sensor and 12-bit A/D on (paper preset for Fig. 2). Metrics are taken after"
                " the first reference period. docs/reproduction.md explains the"
                " interpretation; summary.json holds every number below.")
    path = out / "report.md"
    path.write_text("\n".join(lines) + "\n")
    return path
