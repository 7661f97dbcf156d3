"""`piezo bench NAME`: the timing figures of docs/performance.md (storm, join: of docs/safety.md;
host: the machine's own, before any node); control and tracking: the tracking tables of
docs/control.md (RMS errors, not timings), offline and in real time; tune: docs/tuning.md's
tuned tracking in real time; scan: the scan table of docs/scanning.md.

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
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from piezo_control.cli.verb import fail, parse

__all__ = ["BENCHMARKS", "DESCRIPTION", "Benchmark", "add_arguments", "benchmark_parser", "main"]

DESCRIPTION = "the timing benchmarks of docs/performance.md, each beside the naive way"

Option = Callable[[argparse.ArgumentParser], object]  # adds one option to a benchmark's parser


def duration(default: float, meaning: str) -> Option:
    """``--duration``: ``meaning`` [s], ``default`` unless given."""
    return lambda parser: parser.add_argument("--duration", type=float, default=default,
                                              help=f"{meaning} (default {default:g})")


def cases(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--case", action="append",
                        help="only the cases whose description contains this text (repeatable;"
                             " default all)")


def periods(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--periods", type=int, default=20000,
                        help="periods per preset (default 20000)")


def batch(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--batch", type=int, default=1000,
                        help="loops in the batch (default 1000)")
    parser.add_argument("--batch-duration", type=float, default=1.0,
                        help="simulated seconds of each batch loop (default 1)")


def stages_and_layers(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--stage", action="append",
                        help="a stage, 'PRESET' or 'PRESET:PERTURBATION' (repeatable; default"
                             " every preset and px300 +/-20 %%)")
    parser.add_argument("--layer", action="append", help="a controller layer, e.g."
                        " 'adaptive + learning' (repeatable; default all)")


def restarts(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--restarts", type=int, default=10,
                        help="kills and restarts of the controller in a row (default 10)")


def minutes(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--minutes", type=int, default=30,
                        help="minutes of real time (default 30)")


def compositions(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--nodes", action="append", choices=("processes", "composed"),
                        help="the three nodes in three processes or composed in one"
                             " (repeatable; default both)")


def tuned_stages(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--stage", action="append",
                        help="px300 or a seed of the model family (the plant's stage_seed;"
                             " repeatable; default px300 and the held-out seeds 1000-1005)")


def scan_frames(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--lines", type=int, default=100,
                        help="lines of a raster's frame (default 100)")
    parser.add_argument("--frames", type=int, default=12,
                        help="frames of each run, the last one measured (default 12)")
    parser.add_argument("--image", type=Path, default=None,
                        help="a PNG of the 10 Hz raster's last frame (default none)")
    parser.add_argument("--nodes", action="store_true",
                        help="through the nodes (three processes, a recorded bag), not offline;"
                             " the rasters and the spiral")


@dataclass(frozen=True)
class Benchmark:
    """A benchmark's one-line description and its options (``--json`` besides)."""

    description: str
    options: tuple[Option, ...]


# Each benchmark is the module piezo_control.cli.bench.NAME with run(args) -> int. Its
# description and options are here, so that `piezo bench --help` and `piezo bench NAME --help`
# come at once and without ROS: the modules import ROS and numpy, and only to run.
BENCHMARKS = {
    "host": Benchmark("what the machine gives a 1 kHz loop before any node: wake-ups, stalls",
                      (duration(10.0, "seconds of the deadline loop; the busy loop runs half"),)),
    "loop": Benchmark("the real-time loop over DDS: rate, latency, stale samples, CPU",
                      (duration(60.0, "wall-clock seconds per case"), cases)),
    "storm": Benchmark("the loop during a storm of atomic sets of the controller's gains",
                       (duration(10.0, "seconds of the storm per case"), cases)),
    "join": Benchmark("the loop while tools join the graph again and again, beside busy CPUs",
                      (duration(60.0, "wall-clock seconds per case"), cases)),
    "restart": Benchmark("the controller killed and restarted into a running plant, again and"
                         " again: the time to track", (restarts,)),
    "soak": Benchmark("the loop for many minutes under a steady parameter storm: memory and"
                      " stale share per minute, the bag complete", (minutes,)),
    "plant": Benchmark("CPU per simulated 1 ms period of each LuGre preset's stage",
                       (periods,)),
    "offline": Benchmark("the offline closed loop's speed: one loop, and a batch of loops",
                         (duration(10.0, "simulated seconds of the one loop"), batch)),
    "lockstep": Benchmark("how much faster than real time a lockstep run goes through the nodes",
                          (duration(10.0, "simulated seconds of each run"), cases)),
    "control": Benchmark("RMS error of each controller layer on every stage model, offline",
                         (duration(13.0, "simulated seconds of each run, the error taken over"
                                         " the last one"), stages_and_layers)),
    "tracking": Benchmark("the tracking table in real time over DDS, beside the offline core",
                          (duration(12.0, "seconds of learning per reference"), compositions)),
    "tune": Benchmark("piezo tune live on a running plant, then the loop it tunes, on px300 and on"
                      " stages of the family no one tuned",
                      (duration(12.0, "seconds of learning per reference"), tuned_stages)),
    "scan": Benchmark("rasters, a spiral and a Lissajous figure on px300_xy, offline or through"
                      " the nodes",
                      (scan_frames,)),
}


def benchmark_parser(name: str) -> argparse.ArgumentParser:
    """`piezo bench NAME`'s parser: its own options and ``--json``."""
    result = argparse.ArgumentParser(prog=f"piezo bench {name}",
                                     description=BENCHMARKS[name].description)
    for option in BENCHMARKS[name].options:
        option(result)
    result.add_argument("--json", type=Path, default=None,
                        help=f"where to write the JSON (default bench_{name}.json)")
    return result


def add_arguments(parser: argparse.ArgumentParser) -> None:
    width = max(map(len, BENCHMARKS))
    listing = "\n".join(f"  {name:<{width}}  {benchmark.description}"
                        for name, benchmark in BENCHMARKS.items())
    parser.epilog = (f"benchmarks:\n{listing}\n\n"
                     "`piezo bench NAME --help` gives the benchmark's options.")
    parser.add_argument("name", metavar="NAME", help="one of the benchmarks below")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="the benchmark's options")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    if args.name not in BENCHMARKS:
        return fail(f"piezo bench: no benchmark {args.name!r}; the benchmarks:"
                    f" {', '.join(BENCHMARKS)}")
    options = benchmark_parser(args.name).parse_args(args.args)
    return importlib.import_module(f"{__name__}.{args.name}").run(options)
