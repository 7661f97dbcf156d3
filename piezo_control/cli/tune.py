"""`piezo tune BAG`: a complete controller parameter file for the stage of an identification
record (`piezo run excitation`'s, piezo_control.references.excitation), designed on the
identified model (piezo_control.tuning, docs/tuning.md).

It fits the record (eq. (10), the first mode, both feedforwards, the sensor noise from the
rests, the command delay from the sweep's phase), designs the adaptive law for that delay
and the learning convergent at it and every later one up to 3 samples (at it alone, a higher Q,
only where that converges 3 samples late and stays bounded 1-3 samples late for 16 s), with the
mode's mass, stiffness and gain +/-20 %, and picks among the few best by offline runs of the
identified model. It prints the model, the margins and the tracking it predicts on the standard
references, writes the parameter file (each value commented with where it came from) and, with
``--plot``, the designed loop's Bode plot.

    piezo run plant                     # or the stage's driver
    piezo record ident & piezo run excitation
    piezo tune ident --output tuned.yaml --plot bode.png
    piezo run loop --ros-args --params-file tuned.yaml

``--live`` makes the record itself, on a running plant or driver: it starts the package's
excitation and recorder nodes (`piezo run excitation`, `piezo record`) in NAMESPACE, waits for
the program's end, stops the recorder and tunes its bag (kept beside the output file).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

from piezo_control.cli.verb import fail, parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "design a complete controller parameter file from an identification bag"
LIVE_START = 30.0  # [s] for the nodes to start and the program to begin, on a loaded host


def record_live(namespace: str, bag: Path) -> Path:
    """The identification program through the running plant of ``namespace``, recorded into
    ``bag`` (new): the excitation and recorder nodes, until the program's last command."""
    import shutil

    from piezo_control.references.excitation import program_duration
    from piezo_control.ros.processes import start_node, stop

    shutil.rmtree(bag, ignore_errors=True)
    remap = ["-r", f"__ns:={namespace}"] if namespace.strip("/") else []
    logs = bag.parent
    recorder = start_node("recorder", [*remap, "-p", f"output:={bag}"],
                          log=logs / f"{bag.name}_recorder.log")
    excitation = start_node("excitation", remap, log=logs / f"{bag.name}_excitation.log")
    progress(f"the excitation's {program_duration():g} s program on the plant of {namespace}")
    try:
        excitation.wait(program_duration() + LIVE_START)
    except subprocess.TimeoutExpired:
        stop(excitation)
        stop(recorder)
        raise RuntimeError(f"the program did not end in {program_duration() + LIVE_START:g} s:"
                           f" is a plant running in {namespace}? ({logs}/{bag.name}_*.log)")
    finally:
        stop(recorder)
    if excitation.returncode != 0:
        raise RuntimeError(f"the excitation exited with {excitation.returncode}"
                           f" ({logs}/{bag.name}_excitation.log)")
    return bag


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bag", type=Path, nargs="?", help="the excitation's open-loop bag"
                        " (displacement, voltage_command); none with --live")
    parser.add_argument("--live", action="store_true",
                        help="record the excitation on the running plant or driver first")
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
    if args.live == (args.bag is not None):
        return fail("give a BAG or --live, one of them")
    if args.live:
        require("rclpy", for_="piezo tune --live")
        try:
            args.bag = record_live(args.namespace, args.output.with_suffix(".bag"))
        except RuntimeError as error:
            return fail(str(error))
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
