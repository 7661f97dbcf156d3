"""`piezo reproduce --out DIR`: every experiment of the paper (Figs. 2, 5, 7-10), recorded as bags,
analysed, and reported as DIR/report.md and DIR/summary.json.

Steps: (1) record an open-loop excitation of the px300 stage and identify eq. (10) from it
(`piezo identify`), (2) run each case (Figs. 2 and 5 open loop; Figs. 7-10 closed loop, with a
PI twin of every adaptive sine) under three controller configurations: "tuned"
(config/px300_reproduction.yaml plus the identified estimates), "interpreted" (the printed
gains read in the paper's signal domain, see INTERPRETED) and "printed" (the paper's numbers
taken literally in SI units), (3) analyse every bag with `piezo analyze`'s code and
draw the figures. Closed-loop cases run through the real nodes unless --offline is given; the
open-loop cases always run in the core (there is no controller node in an open loop).
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

from piezo_control.cli.verb import fail, output_directory, parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "every experiment of the paper, recorded as bags, analysed and reported"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from piezo_control.experiments.reproduction import CONFIGURATIONS, FIGURES

    parser.add_argument("--out", type=Path, required=True, help="output directory")
    parser.add_argument("--offline", action="store_true",
                        help="run the closed loops in the core instead of the nodes")
    parser.add_argument("--realtime", action="store_true",
                        help="nodes in real time rather than in lockstep (slower, not exact)")
    cpus = len(os.sched_getaffinity(0))
    parser.add_argument("--lanes", type=int, default=cpus,
                        help="lockstep: sets of nodes running cases side by side, lane i on"
                             f" ROS_DOMAIN_ID + i (default: one a CPU this process may use,"
                             f" {cpus} here)")
    parser.add_argument("--configurations", nargs="+", choices=CONFIGURATIONS,
                        default=list(CONFIGURATIONS))
    parser.add_argument("--figures", nargs="+", choices=FIGURES,
                        default=None, help="only these figures' cases (default all)")


class Progress:
    """A one-line text progress bar on stderr; called with (done, total, label)."""

    def __init__(self) -> None:
        self.started = time.monotonic()

    def __call__(self, done: int, total: int, label: str) -> None:
        filled = int(30 * done / total)
        elapsed = time.monotonic() - self.started
        sys.stderr.write(f"\r[{'#' * filled}{'.' * (30 - filled)}] {done}/{total}"
                         f" {elapsed:5.1f} s {label[:48]:<48}")
        sys.stderr.flush()
        if done == total:
            sys.stderr.write("\n")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, "matplotlib", "scipy", for_="piezo reproduce")
    if not args.offline:
        require("rclpy", for_="piezo reproduce (without --offline)")
    from piezo_control.experiments.report import write_report
    from piezo_control.experiments.reproduction import record_offline, reproduce, summary

    problem = output_directory(args.out)
    if problem is not None:
        return fail(problem)
    started = time.monotonic()
    runner = None
    if not args.offline:  # the only part that needs ROS
        from piezo_control.ros.reproduction import NodeRunner

        runner = NodeRunner(not args.realtime, args.out / "logs", args.lanes)
    try:
        outcomes = reproduce(args.out, record_offline if runner is None else runner.record,
                             tuple(args.configurations),
                             None if args.figures is None else tuple(args.figures),
                             progress=Progress())
    finally:
        if runner is not None:
            runner.close()
    entries = summary(outcomes, args.out)
    (args.out / "summary.json").write_text(json.dumps(entries, indent=2))
    write_report(outcomes, args.out,
                 mode="offline" if runner is None else runner.describe(),
                 started=started)
    print(f"wrote {args.out / 'report.md'} and {args.out / 'summary.json'}"
          f" in {time.monotonic() - started:.0f} s")
    return 0
