"""`piezo analyze BAG [BAG ...]`: metrics table (Markdown, JSON) and paper-style figures (PNG).

Reads bags written by our recorder, by the offline core or by `ros2 bag record` of the same
topics. Metrics are taken after the first reference period (``--skip`` seconds otherwise);
each row says its window. Several bags go side by side in one table and one figure.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from piezo_control.cli.verb import fail, output_directory, parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "metrics (Markdown, JSON) and paper-style figures of recorded bags"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("bags", nargs="+", type=Path, help="rosbag2 bag directories")
    parser.add_argument("--out", type=Path, default=Path("analysis"), help="output directory")
    parser.add_argument("--skip", type=float, default=1.0,
                        help="seconds left out at the start of each run (default 1 s)")
    parser.add_argument("--namespace", default="/", help="namespace the topics were under")
    parser.add_argument("--voltage-limits", type=float, nargs=2, default=None,
                        metavar=("LOW", "HIGH"), help="command limits [V] for saturated time")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "matplotlib", for_="piezo analyze")
    from piezo_control.bags.runs import read_run
    from piezo_control.core.analysis import analyse, figure, markdown_table

    try:  # a missing, empty or unreadable bag: one line naming it
        runs = [read_run(bag, args.namespace) for bag in args.bags]
    except (OSError, ValueError) as error:
        return fail(str(error))
    problem = output_directory(args.out)
    if problem is not None:
        return fail(problem)
    limits = tuple(args.voltage_limits) if args.voltage_limits else None
    rows = [analyse(bag.name, run, args.skip, limits) for bag, run in zip(args.bags, runs)]
    table = markdown_table(rows)
    (args.out / "metrics.md").write_text(table + "\n")
    (args.out / "metrics.json").write_text(json.dumps(
        {row.label: None if row.metrics is None else row.metrics.as_dict() for row in rows},
        indent=2))
    png = figure(rows, args.out / "figure.png")
    print(table)
    print(f"wrote {args.out / 'metrics.md'}, {args.out / 'metrics.json'} and {png}")
    return 0
