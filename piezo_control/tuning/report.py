"""What `piezo tune` prints: the identified model, the design's margins and the tracking it
predicts, as plain-text tables."""

from __future__ import annotations

import math

from piezo_control.tuning.design import Design
from piezo_control.tuning.late_check import LONG_LATE_DURATION
from piezo_control.tuning.learning_design import CONVERGENCE_MARGIN
from piezo_control.tuning.loop import DELAYS


def _number(value: float, unit: str = "", digits: int = 3) -> str:
    if math.isinf(value):
        return "none"
    return f"{value:.{digits}g}{unit}"


def identified_lines(design: Design) -> list[str]:
    """The identified model, one quantity a line."""
    s = stage = design.stage
    lines = ["identified model",
             f"  first mode        {s.frequency:.1f} Hz, damping {s.damping:.3f} ({s.mode_source})",
             f"  small-signal gain {s.gain * 1e6:.3f} um/V; sliding {1e6 / s.sliding_stiffness:.3f}"
             " um/V (eq. (10))",
             f"  KE                {s.ke:.4g} m/(s^2 V)",
             f"  sensor noise      {s.noise * 1e9:.1f} nm RMS (from the rests),"
             f" A/D step {s.lsb * 1e9:.1f} nm",
             f"  command delay     {s.delay} samples (the sweep's phase against the mode's)"]
    if stage.lugre is not None:
        f = stage.lugre
        lines.append(f"  friction (H3-H4)  s0 {f.bristle_stiffness:.4g} V/m, fc {f.coulomb:.3g} V,"
                     f" fs {f.stiction:.3g} V, vs {f.stribeck_velocity:.3g} m/s;"
                     f" fits to {f.fit_rms * 1e3:.1f} mV")
    if stage.hysteresis is not None:
        lines.append(f"  hysteresis (H1)   fits to {stage.hysteresis.fit_rms * 1e3:.1f} mV")
    return lines


def design_lines(design: Design) -> list[str]:
    """The law, its margins at each delay, the learning and its convergence."""
    law, learning = design.law, design.learning
    lines = ["design",
             f"  law               k1 {law.k1:g} 1/s, k2 {law.k2:g} 1/s, velocity filter"
             f" {law.velocity_cutoff:.0f} Hz, notch "
             + (f"{law.notch_frequency:.0f} Hz" if law.notch_frequency else "none"),
             f"  robust            {'yes' if design.robust else 'NO'}: linear loop stable at the"
             " record's delay with mass, stiffness, gain +/-20 % and half the damping;"
             " bounded 3 samples late on each of them on the identified model",
             "  delay [samples]   gain margin   phase margin   delay margin   stable"]
    for m in design.margins:
        lines.append(f"  {m.delay:<17} {_number(m.gain, ' dB'):<13} "
                     f"{_number(m.phase, ' deg'):<14} {_number(m.delay_margin, ' samples'):<14} "
                     f"{'yes' if m.stable else 'NO'}")
    lines.append(f"  learning          gain {learning.gain:g}, lead {learning.lead} samples,"
                 f" Q {learning.cutoff:.0f} Hz, L at {learning.filter_frequency:.0f} Hz"
                 f" (zeta {learning.filter_damping:.2f})")
    designed = ("the record's delay alone, bounded later by runs of"
                f" {LONG_LATE_DURATION:g} s" if learning.delays == (design.stage.delay,)
                and design.stage.delay < DELAYS[-1] else "the record's delay and every later one")
    lines.append(f"  learning's convergence margin 1 - max rho (designed >= {CONVERGENCE_MARGIN:g}"
                 f" at {designed} (record: {design.stage.delay}), on every corner where the"
                 " linear loop is stable), by delay: "
                 + ", ".join(f"{d}: " + ("linear loop unstable" if math.isnan(rho)
                                         else f"{1.0 - rho:+.2f}")
                             for d, rho in learning.convergence.items()))
    return lines


def prediction_lines(design: Design) -> list[str]:
    """The predicted tracking against its target, a reference a line."""
    lines = [f"predicted on the identified model ({design.searched} offline runs searched)",
             f"  {'reference':<28} {'RMS error':>10} {'target':>8}"]
    for name, error in design.predicted.items():
        goal = design.goal[name]
        mark = "" if error <= goal else "  over"
        lines.append(f"  {name:<28} {error * 1e9:>7.1f} nm {goal * 1e9:>5.0f} nm{mark}")
    return lines


def report_lines(design: Design) -> list[str]:
    """Every table, a blank line between them."""
    return [*identified_lines(design), "", *design_lines(design), "", *prediction_lines(design)]
