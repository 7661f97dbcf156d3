"""`piezo identify BAG`: least-squares fit of the control model eq. (10) to an open-loop bag.

    x2' = KE u - [theta0 sgn(x2) + theta1 x1 + theta2 x2 + theta3]                (10)

The fit (piezo_control.core.identify) solves eq. (10) for the displacement x1, with x2 and x2'
from a Savitzky-Golay filter over ``--window`` samples. The excitation must reach the resonance
for theta1 and KE to separate: `piezo reproduce` records a 1 Hz triangle (friction, stiffness)
plus a 5-150 Hz chirp (inertia). Quality is reported as the RMS of the displacement fit and of
a free run of eq. (10) with the fitted values. The same record fits the hysteresis feedforward
eq. (H1) and the LuGre friction feedforward eq. (H3)-(H4) (``feedforward_*`` parameters in the
same file); both want slow sines of a few amplitudes rather than the chirp.
"""

from __future__ import annotations

import argparse
import json
import sys
from dataclasses import asdict
from pathlib import Path

from piezo_control.cli.verb import fail, parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "fit the control model eq. (10) to an open-loop bag, as controller parameters"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from piezo_control.core.hysteresis import FeedforwardConfig
    from piezo_control.core.identify import DEFAULT_WINDOW
    from piezo_control.core.notch import NotchConfig

    parser.add_argument("bag", type=Path, help="open-loop bag (displacement, voltage_command)")
    parser.add_argument("--output", type=Path, default=Path("identified.yaml"),
                        help="parameter file for the controller (default identified.yaml)")
    parser.add_argument("--window", type=int, default=DEFAULT_WINDOW,
                        help="Savitzky-Golay window [samples], odd")
    parser.add_argument("--namespace", default="/", help="namespace the topics were under")
    parser.add_argument("--resonance", action="store_true",
                        help="also the stage's first mode (frequency, damping) from a sweep"
                        " through it (piezo_control.core.frequency_response, eq. (F2)),"
                        " written as the notch eq. (N1) on it")
    parser.add_argument("--notch-quality", type=float, default=NotchConfig().notch_quality,
                        help="notch_quality of the notch written with --resonance (centre over"
                        " -3 dB width; default %(default)s, wide enough for a mode that moves)")
    parser.add_argument("--radius", type=float, default=FeedforwardConfig().feedforward_radius,
                        help="feedforward_radius r of eq. (H1) [m]: play operator i has radius i r")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "scipy", for_="piezo identify")
    from piezo_control.bags.runs import read_run
    from piezo_control.core.identify import fit, fit_hysteresis, fit_lugre, write_parameter_file

    try:
        run = read_run(args.bag, args.namespace)
    except (OSError, ValueError) as error:
        return fail(str(error))
    result = fit(run.time, run.displacement, run.command, args.window)
    hysteresis = lugre = None
    skip = int(run.time.searchsorted(run.time[0] + 1.0))  # the plays and z start from 0
    try:
        hysteresis = fit_hysteresis(run.displacement, run.command, args.radius, skip=skip)
    except ValueError as error:
        print(f"piezo identify: no hysteresis feedforward: {error}", file=sys.stderr)
    try:
        lugre = fit_lugre(run.time, run.displacement, run.command, args.window, skip=skip)
    except ValueError as error:
        print(f"piezo identify: no lugre feedforward: {error}", file=sys.stderr)
    mode = None
    if args.resonance:
        import numpy as np

        from piezo_control.core.frequency_response import identify_resonance

        try:
            mode = identify_resonance(run.command, run.displacement,
                                      float(np.median(np.diff(run.time))))
        except ValueError as error:
            return fail(f"--resonance: {error}")
    notch = mode.notch_parameters(args.notch_quality) if mode else None
    if notch:
        from piezo_control.core.controller import CONTROLLER_PARAMS
        from piezo_control.core.parameters import validated

        try:  # the controller's own ranges: a file it would refuse is not written
            validated(CONTROLLER_PARAMS, notch)
        except ValueError as error:
            return fail(f"--resonance: {error}")
    write_parameter_file(result, args.output, hysteresis=hysteresis, lugre=lugre, notch=notch)
    print(json.dumps({**asdict(result), "hysteresis": hysteresis and asdict(hysteresis),
                      "lugre": lugre and asdict(lugre)}, indent=2))
    if mode:
        print(json.dumps({"resonance": asdict(mode)}, indent=2))
    print(f"wrote {args.output}")
    return 0
