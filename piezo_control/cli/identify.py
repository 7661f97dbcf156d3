"""`piezo identify BAG`: least-squares fit of the control model eq. (10) to an open-loop bag.

    x2' = KE u - [theta0 sgn(x2) + theta1 x1 + theta2 x2 + theta3]                (10)

The fit (piezo_control.analysis.identify) solves eq. (10) for the displacement x1, with x2 and x2'
from a Savitzky-Golay filter over ``--window`` samples; the hysteresis feedforward eq. (H1) and
the LuGre friction feedforward eq. (H3)-(H4) are fitted to the same record (``feedforward_*``
parameters in the same file). Each model wants its own excitation: eq. (10) a chirp towards
the resonance (for theta1 and KE to separate), the feedforwards slow sines of a few
amplitudes, ``--resonance`` a small sweep through the mode. The ``excitation`` node's program
(`piezo run excitation`, piezo_control.references.excitation) records all three, a rest of 0 V after
each, and the fits take the record apart at its rests: eq. (10) on the first fast section,
the feedforwards on the longest slow one, the resonance on the last fast one. A record
without rests (`piezo reproduce`'s triangle and chirp) is fitted whole. Quality is reported as
the RMS of each fit, and for eq. (10) of a free run with the fitted values. The file holds only
what the controller takes: a fit above its quality bound, or a value out of its parameter's
range, is left out, said in one line and in the file (piezo_control.analysis.identify.acceptance);
``feedforward`` is set to the model that explains the record best where the controller takes it.

A bag whose displacement names several joints (a stage of several axes) gives their coupling
instead (eq. (C1), piezo_control.analysis.scan_coupling): from a record driving one axis at a
time, the others at 0 V, the file holds the controller's ``joints`` and ``coupling``.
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
HELD_WARN = 0.005  # of the slow section's steps holding the command before: say so
STEADY_SHARE = 0.5  # of the slow section's samples, fewer steady ones leave the feedforwards out


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from piezo_control.analysis.identify import DEFAULT_WINDOW
    from piezo_control.control.feedforward import FeedforwardConfig
    from piezo_control.control.notch import NotchConfig

    parser.add_argument("bag", type=Path, help="open-loop bag (displacement, voltage_command)")
    parser.add_argument("--output", type=Path, default=Path("identified.yaml"),
                        help="parameter file for the controller (default identified.yaml)")
    parser.add_argument("--window", type=int, default=DEFAULT_WINDOW,
                        help="Savitzky-Golay window [samples], odd")
    parser.add_argument("--namespace", default="/", help="namespace the topics were under")
    parser.add_argument("--resonance", action="store_true",
                        help="also the stage's first mode (frequency, damping) from a sweep"
                        " through it (piezo_control.analysis.frequency_response, eq. (F2)),"
                        " written as the notch eq. (N1) on it")
    parser.add_argument("--notch-quality", type=float, default=NotchConfig().notch_quality,
                        help="notch_quality of the notch written with --resonance (centre over"
                        " -3 dB width; default %(default)s, wide enough for a mode that moves)")
    parser.add_argument("--radius", type=float, default=FeedforwardConfig().feedforward_radius,
                        help="feedforward_radius r of eq. (H1) [m]: play operator i has radius i r")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "scipy", for_="piezo identify")
    import numpy as np

    from piezo_control.analysis.identify import (
        commanded_samples,
        fit_record,
        write_parameter_file,
    )
    from piezo_control.analysis.identify.signals import RING_DOWN
    from piezo_control.bags.runs import read_run
    from piezo_control.bags.scan_runs import displacement_joints
    from piezo_control.control.config import CONTROLLER_PARAMS

    for option, name, value in (("--notch-quality", "notch_quality", args.notch_quality),
                                ("--radius", "feedforward_radius", args.radius)):
        try:  # asked for, not fitted: a value the controller refuses is an error
            CONTROLLER_PARAMS[name].validate(value)
        except ValueError as error:
            return fail(f"{option}: {error}")
    try:
        if len(joints := displacement_joints(args.bag, args.namespace)) > 1:
            return identify_coupling(args, joints)
        run = read_run(args.bag, args.namespace)
    except (OSError, ValueError) as error:
        return fail(str(error))
    try:
        samples = commanded_samples(run.command)
    except ValueError as error:
        return fail(f"{args.bag}: {error}")
    if samples.keep.start:
        print(f"piezo identify: the first {samples.keep.start} samples left out: recorded before"
              " the first voltage_command", file=sys.stderr)
    if samples.filled:
        print(f"piezo identify: {samples.filled} samples missing from the bag: the command held"
              " before each taken from the sample after, the feedforward fits leave them out",
              file=sys.stderr)
    time, displacement = run.time[samples.keep], run.displacement[samples.keep]
    command = samples.command
    fitted = fit_record(time, displacement, command, args.radius, args.window)
    if fitted.held_share > HELD_WARN:
        print(f"piezo identify: {fitted.held_share:.1%} of the slow section's steps held the"
              f" command before (late commands): the feedforward fits leave out {RING_DOWN:g} s"
              f" after each kink of the command, {fitted.steady_share:.0%} of the section kept",
              file=sys.stderr)
    left_out = {name: f"not fitted: {why}" for name, why in fitted.refused.items()}
    hysteresis, lugre = fitted.hysteresis, fitted.lugre
    if fitted.steady_share < STEADY_SHARE:  # late commands all over: the record is not enough
        for name in ("hysteresis", "lugre"):
            left_out.setdefault(name, f"fitted on {fitted.steady_share:.0%} of the slow section"
                                f" only (below {STEADY_SHARE:.0%}): record it in lockstep, or"
                                " on a machine that answers in time")
        hysteresis = lugre = None
    mode = notch = None
    if args.resonance:
        from piezo_control.analysis.frequency_response import identify_resonance
        from piezo_control.analysis.identify.acceptance import resonance_problem

        period = float(np.median(np.diff(time)))
        try:
            mode = identify_resonance(*fitted.sections["resonance"].of(command, displacement),
                                      period)
        except ValueError as error:
            left_out["notch"] = f"no resonance: {error}"
        if mode and (problem := resonance_problem(mode)):
            left_out["notch"] = f"resonance at {mode.frequency:.1f} Hz: {problem}"
        elif mode:
            notch = mode.notch_parameters(args.notch_quality)
    written = write_parameter_file(fitted.dynamics, args.output, hysteresis=hysteresis,
                                   lugre=lugre, notch=notch, left_out=left_out)
    for name, why in written.left_out.items():  # one line each, as in the file
        print(f"piezo identify: left out {name}: {why}", file=sys.stderr)
    if written.feedforward and "feedforward" not in written.left_out:
        print(f"piezo identify: {written.choice}: set", file=sys.stderr)
    sections = {name: [round(float(time[s.start]), 3), round(float(time[s.stop - 1]), 3)]
                for name, s in fitted.sections.items()}
    print(json.dumps({**asdict(fitted.dynamics),
                      "hysteresis": fitted.hysteresis and asdict(fitted.hysteresis),
                      "lugre": fitted.lugre and asdict(fitted.lugre), "sections_s": sections,
                      "feedforward": written.feedforward}, indent=2))
    if mode:
        print(json.dumps({"resonance": asdict(mode)}, indent=2))
    print(f"wrote {args.output}")
    return 0


def identify_coupling(args: argparse.Namespace, joints: list[str]) -> int:
    """A bag of several joints: their coupling C_hat (eq. (C1)) from an open-loop record
    driving one axis at a time (piezo_control.analysis.scan_coupling), as the controller's
    ``joints`` and ``coupling``."""
    from piezo_control.analysis.scan_coupling import coupling_from_record, write_coupling_file
    from piezo_control.bags.scan_runs import read_axes_record

    readings, commands, period = read_axes_record(args.bag, joints, args.namespace)
    coupling = coupling_from_record(readings, commands, period)
    write_coupling_file(args.output, joints, coupling)
    print(json.dumps({"joints": joints, "coupling": coupling.ravel().tolist()}, indent=2))
    print(f"wrote {args.output}")
    return 0
