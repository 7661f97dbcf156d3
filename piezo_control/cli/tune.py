"""`piezo tune BAG`: a complete controller parameter file for the stage of an identification
record (`piezo run excitation`'s, piezo_control.references.excitation), designed on the
identified model (piezo_control.tuning, docs/tuning.md).

It fits the record (eq. (10), the first mode, both feedforwards, the sensor noise from the
rests), designs the adaptive law for 0-3 samples of command delay with the mode's mass,
stiffness and gain +/-20 %, the learning from the identified loop's own response, and picks
among the few best by offline runs of the identified model. It prints the model, the margins
and the tracking it predicts on the standard references, writes the parameter file (each value
commented with where it came from) and, with ``--plot``, the designed loop's Bode plot.

    piezo run plant                     # or the stage's driver
    piezo record ident & piezo run excitation
    piezo tune ident --output tuned.yaml --plot bode.png
    piezo run loop --ros-args --params-file tuned.yaml
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

from piezo_control.cli.verb import fail, parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "design a complete controller parameter file from an identification bag"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, help="the excitation's open-loop bag (displacement,"
                        " voltage_command)")
    parser.add_argument("--output", type=Path, default=Path("tuned.yaml"),
                        help="parameter file for the controller (default tuned.yaml)")
    parser.add_argument("--plot", type=Path, default=None,
                        help="also the designed loop's Bode plot (PNG)")
    parser.add_argument("--namespace", default="/", help="namespace the topics were under")


def progress(message: str) -> None:
    """Long work says what it does, on stderr."""
    print(f"piezo tune: {message}", file=sys.stderr, flush=True)


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "scipy", for_="piezo tune")
    from piezo_control.bags.runs import read_run
    from piezo_control.tuning.blas import one_blas_thread
    from piezo_control.tuning.design import design
    from piezo_control.tuning.model import identify_stage, record_of_run
    from piezo_control.tuning.parameter_file import write_parameter_file
    from piezo_control.tuning.report import report_lines

    try:
        record = record_of_run(read_run(args.bag, args.namespace))
    except (OSError, ValueError) as error:
        return fail(f"{args.bag}: {error}")
    start = time.monotonic()
    with one_blas_thread():
        progress(f"fitting {record.time.size} samples (eq. (10), mode, friction, hysteresis)")
        try:
            stage = identify_stage(record)
        except ValueError as error:
            return fail(f"{args.bag}: {error}")
        result = design(stage, progress)
    print("\n".join(report_lines(result)))
    write_parameter_file(result, args.output, str(args.bag))
    print(f"wrote {args.output} ({time.monotonic() - start:.1f} s of fitting and design)")
    if args.plot:
        require("matplotlib", for_="piezo tune --plot")
        from piezo_control.tuning.bode import bode_figure

        print(f"wrote {bode_figure(result, args.plot)}")
    return 0
