"""`piezo record [BAG] [--ros-args ...]`: record the package's topics (parameter `topics` for
others) into the bag directory BAG until SIGINT; BAG must not exist yet. Default BAG:
recording_<YYYY_MM_DD-HH_MM_SS>; `ros2 param set /recorder output NEXT` switches bags."""

from __future__ import annotations

import argparse
import sys

from piezo_control.cli.verb import parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "record the loop's topics into a bag, as `ros2 bag record -o BAG`"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.epilog = "--ros-args ... as for ros2 run, e.g. -p topics:=[displacement,voltage_command]"
    parser.add_argument("bag", nargs="?", help="bag directory to create")


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    args = parse(__name__, argv[:split])
    require(*BAGS, "rclpy", for_="piezo record")
    ros_args = argv[split:] or ["--ros-args"]
    if args.bag:
        ros_args = [*ros_args, "-p", f"output:={args.bag}"]
    from piezo_control.ros.nodes import recorder

    return recorder.main(["recorder", *ros_args])
