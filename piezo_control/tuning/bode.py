"""The designed loop's Bode plot: |L| and its phase at each command delay of the design, |T|
(the law's reference to the position) and the learning's rho per period (tuning.loop)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from piezo_control.tuning import loop
from piezo_control.tuning.design import Design
from piezo_control.tuning.loop import DELAYS, nominal_mode


def bode_figure(design: Design, path: Path) -> Path:
    """Draw the design's loop to ``path`` (PNG): three panels over log f.

    Parameters
    ----------
    design : Design
        The tune's design.
    path : pathlib.Path
        The PNG written.

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    stage, law, learning = design.stage, design.law, design.learning
    mode = nominal_mode(stage)
    f, z = loop.unit_circle(stage.period, 1500)
    figure, (gain, phase, learned) = plt.subplots(3, 1, figsize=(8, 9), sharex=True)
    for delay in DELAYS:
        values = loop.loop_gain(mode, law, z, delay)
        gain.semilogx(f, 20 * np.log10(np.abs(values)), label=f"L, {delay} samples late")
        phase.semilogx(f, np.degrees(np.unwrap(np.angle(values))), label=f"{delay} samples")
    t = loop.tracking(mode, law, z, stage.delay)
    gain.semilogx(f, 20 * np.log10(np.abs(t)), "k--", label="T (law's reference to position)")
    gain.axhline(0.0, color="grey", lw=0.5)
    gain.axvline(stage.frequency, color="grey", ls=":", lw=0.8)
    gain.set_ylabel("magnitude [dB]")
    gain.set_title(f"designed loop: k1 {law.k1:g}, k2 {law.k2:g} 1/s, velocity filter"
                   f" {law.velocity_cutoff:.0f} Hz; mode {stage.frequency:.1f} Hz")
    gain.legend(fontsize=7)
    for k in range(-3, 1):
        phase.axhline(-180.0 + 360.0 * k, color="grey", lw=0.5)
    phase.set_ylabel("phase of L [deg]")
    phase.legend(fontsize=7)
    for delay in DELAYS:
        rho = loop.convergence(f, loop.tracking(mode, law, z, delay), stage.period,
                               learning.gain, learning.lead, learning.cutoff,
                               learning.filter_frequency, learning.filter_damping)
        learned.semilogx(f, rho, label=f"{delay} samples late")
    learned.axhline(1.0, color="k", lw=0.8)
    learned.set_ylabel("learning's rho per period")
    learned.set_xlabel("frequency [Hz]")
    learned.set_ylim(0.0, 1.5)
    learned.legend(fontsize=7)
    figure.tight_layout()
    figure.savefig(path, dpi=110)
    plt.close(figure)
    return path
