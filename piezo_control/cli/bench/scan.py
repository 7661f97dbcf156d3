"""`piezo bench scan`: the scan table of docs/scanning.md, offline (piezo_control.experiments.
scanning): 100 x 100 um rasters at 10 and 25 Hz a line, a spiral and a Lissajous figure at 25 Hz
on px300_xy, after the learning settled; the 10 Hz frame's error as an image. ``--nodes``: the
rasters and the spiral through the nodes, from a recorded bag (:mod:`.scan_nodes`)."""

from __future__ import annotations

import argparse

from piezo_control.cli.bench.common import finish
from piezo_control.experiments.scanning import scan_table


def run(args: argparse.Namespace) -> int:
    if args.nodes:
        from piezo_control.cli.bench import scan_nodes

        return scan_nodes.run(args)
    rows = scan_table(args.lines, args.frames, args.image)
    if args.image is not None:
        print(f"the 10 Hz raster's last frame: {args.image}")
    return finish("scan", rows, args.json, lines=args.lines, frames=args.frames,
                  window="the last frame; a raster's central 80 % of each line",
                  config="config/px300_demo.yaml on each axis", stage="px300_xy")
