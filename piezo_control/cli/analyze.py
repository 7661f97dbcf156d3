"""`piezo analyze BAG [BAG ...]`: metrics table (Markdown, JSON) and paper-style figures (PNG).

Reads bags written by our recorder, by the offline core or by `ros2 bag record` of the same
topics. Metrics are taken after the first reference period (``--skip`` seconds otherwise);
each row says its window. Several bags go side by side in one table and one figure.

``--frequency-response``: for runs whose reference is a sweep, multisine or noise, the
closed-loop T = Y/R and S = E/R (piezo_control.analysis.frequency_response, eq. (F1)) as a Bode plot
(bode.png), with each run's -3 dB bandwidth and peak sensitivity in metrics.md and metrics.json.

``--scan KIND`` (with ``--scan-rate`` and ``--scan-lines``, the generator's ``frequency`` and
``lines``): bags of an XY loop (piezo_control.bags.scan_runs), their last whole frame's scan
metrics (piezo_control.analysis.scan_metrics: a raster's error of each axis on the central 80 %
of each line, a path's 2-D error) in scan.md and scan.json, and each frame's picture, its error
as an image beside the path (scan_<bag>.png).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from piezo_control.cli.verb import fail, output_directory, parse
from piezo_control.dependencies import BAGS, require
from piezo_control.params.interface import JOINT

DESCRIPTION = "metrics (Markdown, JSON) and paper-style figures of recorded bags"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", type=Path, help="rosbag2 bag directories")
    parser.add_argument("--out", type=Path, default=Path("analysis"), help="output directory")
    parser.add_argument("--skip", type=float, default=1.0,
                        help="seconds left out at the start of each run (default 1 s)")
    parser.add_argument("--namespace", default="/", help="namespace the topics were under")
    parser.add_argument("--joint", default=JOINT,
                        help=f"joint of displacement and reference (default {JOINT})")
    parser.add_argument("--voltage-limits", type=float, nargs=2, default=None,
                        metavar=("LOW", "HIGH"), help="command limits [V] for saturated time")
    parser.add_argument("--frequency-response", action="store_true",
                        help="closed-loop T = Y/R and S = E/R of a sweep, multisine or noise"
                        " reference: bode.png, -3 dB bandwidth and peak sensitivity")
    parser.add_argument("--resolution", type=float, default=1.0,
                        help="--frequency-response: width of a frequency bin [Hz] (default 1)")
    parser.add_argument("--scan", choices=("raster", "spiral", "lissajous"), default=None,
                        help="bags of an XY scan of this kind: its metrics and frame images")
    parser.add_argument("--scan-rate", type=float, default=10.0,
                        help="--scan: the line (turn, x) rate [Hz] (default 10)")
    parser.add_argument("--scan-lines", type=int, default=100,
                        help="--scan: lines (turns, x periods) a frame (default 100)")
    parser.add_argument("--joints", nargs=2, default=("x", "y"), metavar=("FAST", "SLOW"),
                        help="--scan: the joints, fast then slow (default x y)")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "matplotlib", *(["scipy"] if args.frequency_response else []),
            for_="piezo analyze")
    if args.scan is not None:
        return scans(args)
    from piezo_control.analysis.run_report import analyse, figure, markdown_table
    from piezo_control.bags.runs import read_run

    try:  # a missing, empty or unreadable bag: one line naming it
        runs = [read_run(bag, args.namespace, args.joint) for bag in args.bags]
    except (OSError, ValueError) as error:
        return fail(str(error))
    problem = output_directory(args.out)
    if problem is not None:
        return fail(problem)
    limits = tuple(args.voltage_limits) if args.voltage_limits else None
    rows = [analyse(bag.name, run, args.skip, limits) for bag, run in zip(args.bags, runs)]
    table = markdown_table(rows)
    metrics = {row.label: None if row.metrics is None else {
        **row.metrics.as_dict(), "late_command_share": row.late_share} for row in rows}
    written = [args.out / "metrics.md", args.out / "metrics.json"]
    if args.frequency_response:
        try:
            table += "\n\n" + frequency_responses(rows, args, metrics)
        except ValueError as error:
            return fail(f"--frequency-response: {error}")
        written.append(args.out / "bode.png")
    (args.out / "metrics.md").write_text(table + "\n")
    (args.out / "metrics.json").write_text(json.dumps(metrics, indent=2))
    png = figure(rows, args.out / "figure.png")
    print(table)
    print(f"wrote {', '.join(map(str, written))} and {png}")
    return 0


def scans(args: argparse.Namespace) -> int:
    """``--scan``: each bag's last frame's metrics into scan.md and scan.json, its picture."""
    from piezo_control.analysis.scan_figure import scan_figure
    from piezo_control.analysis.scan_metrics import path_error, raster_errors
    from piezo_control.bags.scan_runs import read_scan_run

    try:
        runs = [read_scan_run(bag, args.scan, args.scan_rate, args.scan_lines, args.namespace,
                              args.joints) for bag in args.bags]
    except (OSError, ValueError) as error:
        return fail(str(error))
    if (problem := output_directory(args.out)) is not None:
        return fail(problem)
    nano, metrics = 1e9, {}
    for bag, run in zip(args.bags, runs):
        if args.scan == "raster":
            errors = {f"{e.joint}_{name}_nm": getattr(e, name) * nano
                      for e in raster_errors(run) for name in ("rms", "peak")}
        else:
            error = path_error(run)
            errors = {"path_rms_nm": error * nano, "path_percent": 100.0 * error / run.pattern.size}
        metrics[bag.name] = errors
        scan_figure(run, args.out / f"scan_{bag.name}.png", f"{bag.name}: {args.scan}")
    keys = list(next(iter(metrics.values())))
    lines = [f"| bag | {' | '.join(keys)} |", f"|---|{'---|' * len(keys)}"]
    lines += [f"| {name} | {' | '.join(f'{row[k]:.4g}' for k in keys)} |"
              for name, row in metrics.items()]
    table = "\n".join(lines)
    (args.out / "scan.md").write_text(table + "\n")
    (args.out / "scan.json").write_text(json.dumps(metrics, indent=2))
    print(table)
    print(f"wrote {args.out / 'scan.md'}, {args.out / 'scan.json'} and a scan_<bag>.png a bag")
    return 0


def frequency_responses(rows: list, args: argparse.Namespace, metrics: dict) -> str:
    """Each closed-loop run's response after ``--skip``: into ``metrics`` (its
    'frequency_response'), bode.png and the Markdown table returned."""
    import numpy as np

    from piezo_control.analysis import frequency_response as fr

    loops = []
    for row in rows:
        if row.metrics is None:
            continue  # open loop: no reference
        run = row.run
        kept = run.time >= run.time[0] + args.skip
        period = float(np.median(np.diff(run.time)))
        loop = fr.closed_loop_response(run.reference[kept], run.displacement[kept], period,
                                       args.resolution)
        metrics[row.label]["frequency_response"] = loop.as_dict()
        loops.append((row.label, loop))
    if not loops:
        raise ValueError("no closed-loop run (a run with a reference) among the bags")
    fr.bode_figure(loops, args.out / "bode.png")
    return fr.markdown_table(loops)
