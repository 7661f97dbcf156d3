"""The ROS parameter file `piezo identify` writes: the fits as the controller's parameters, each
with a comment of how well it fits."""

from __future__ import annotations

from pathlib import Path

from piezo_control.analysis.identify.dynamics import Identification
from piezo_control.analysis.identify.friction import LuGreFit
from piezo_control.analysis.identify.hysteresis import HysteresisFit


def write_parameter_file(result: Identification, path: Path, node: str = "/**/controller",
                         hysteresis: HysteresisFit | None = None, lugre: LuGreFit | None = None,
                         notch: dict[str, float] | None = None) -> None:
    """A ROS parameter file that seeds the adaptive controller's initial estimates, with
    ``hysteresis`` its feedforward's weights and with ``notch`` its output path's notch (from
    the identified resonance, Resonance.notch_parameters).

    Parameters
    ----------
    result : Identification
        Eq. (10)'s fit: the initial estimates.
    path : pathlib.Path
        The YAML file written.
    node : str, optional
        The file's node section; ``/**/controller`` by default.
    hysteresis : HysteresisFit or None, optional
        Its feedforward parameters too.
    lugre : LuGreFit or None, optional
        Its feedforward parameters too.
    notch : dict of str to float or None, optional
        ``notch_frequency`` [Hz] and ``notch_quality`` too.
    """
    import yaml

    header = (f"# Initial estimates of eq. (10) identified by `piezo identify` from an open-loop\n"
              f"# record: displacement fit RMS {result.fit_rms * 1e6:.3f} um, free-run RMS "
              f"{result.simulation_rms * 1e6:.3f} um over {result.samples} samples.\n")
    values = result.parameters()
    if hysteresis is not None:
        header += (f"# Feedforward eq. (H1) fitted to the same record: command fit RMS"
                   f" {hysteresis.fit_rms * 1e3:.1f} mV (set feedforward: hysteresis to use it).\n")
        values.update(hysteresis.parameters())
    if lugre is not None:
        header += (f"# Feedforward eq. (H3)-(H4) fitted to the same record: command fit RMS"
                   f" {lugre.fit_rms * 1e3:.1f} mV (feedforward: lugre, with mode adaptive).\n")
        values.update(lugre.parameters())
    if notch is not None:
        header += (f"# Notch eq. (N1) on the identified resonance, {notch['notch_frequency']:.1f}"
                   f" Hz (notch_frequency 0 turns it off).\n")
        values.update(notch)
    body = yaml.safe_dump({node: {"ros__parameters": values}}, sort_keys=False)
    path.write_text(header + body)
