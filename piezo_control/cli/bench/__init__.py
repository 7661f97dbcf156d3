"""`piezo bench host|loop|storm|join|plant|offline|lockstep|control|tracking`: the timing
figures of docs/performance.md (storm, join: of docs/safety.md; host: the machine's own, before
any node); control and tracking: the tracking tables of docs/control.md (RMS errors, not
timings), offline and in real time.

Each prints a table and writes it as JSON (``--json``, default ``bench_<name>.json``), and runs
the naive way beside the package's: the default SingleThreadedExecutor instead of the
EventsExecutor (loop, storm, lockstep), idle CPUs left to halt instead of polling (loop), plain
backward Euler with 10 sub-steps instead of the extrapolated integrator (plant), one scalar loop
after the other instead of the batch (offline), Fast DDS's default shared memory instead of the
nodes' UDP (join), the default timer slack instead of the nodes' 1 ns (host).
Figures are measured, never asserted: the tests only run short versions.
"""

from __future__ import annotations

import argparse
import importlib
from pathlib import Path

from piezo_control.cli.verb import parse

DESCRIPTION = "the timing benchmarks of docs/performance.md, each beside the naive way"
# Each benchmark is the module piezo_control.cli.bench.NAME with run(args) -> int.
BENCHMARKS = ("host", "loop", "storm", "join", "plant", "offline", "lockstep", "control",
              "tracking")
WALL_CLOCK = ("loop", "join")  # --duration default 60 s of wall clock, the others 10 s


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=sorted(BENCHMARKS))
    parser.add_argument("--duration", type=float, default=None,
                        help="seconds per case: loop, join 60 (wall), host, storm, offline 10,"
                             " lockstep 10 (sim), control 13 (sim), tracking 12 (of learning)")
    parser.add_argument("--periods", type=int, default=20000, help="plant: periods per preset")
    parser.add_argument("--batch", type=int, default=1000, help="offline: loops in the batch")
    parser.add_argument("--batch-duration", type=float, default=1.0,
                        help="offline: simulated seconds of each batch loop")
    parser.add_argument("--stage", action="append",
                        help="control: a stage, 'PRESET' or 'PRESET:PERTURBATION' (repeatable;"
                             " default every preset and px300 +/-20 %%)")
    parser.add_argument("--layer", action="append", help="control: a controller layer, e.g."
                        " 'adaptive + learning' (repeatable; default all)")
    parser.add_argument("--nodes", action="append", choices=("processes", "composed"),
                        help="tracking: the three nodes in three processes or composed in one"
                             " (repeatable; default both)")
    parser.add_argument("--case", action="append",
                        help="loop, storm, join, lockstep: only the cases whose description"
                             " contains this text (repeatable; default all)")
    parser.add_argument("--json", type=Path, default=None, help="where to write the JSON")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    if args.duration is None:
        args.duration = (60.0 if args.name in WALL_CLOCK else 13.0 if args.name == "control"
                         else 12.0 if args.name == "tracking" else 10.0)
    return importlib.import_module(f"{__name__}.{args.name}").run(args)
