"""`piezo run NAME [--ros-args ...]`: the node's main with the remaining arguments, as
`ros2 run piezo_control NAME ...` starts it."""

from __future__ import annotations

import argparse
import atexit
import importlib
import os
import sys

from piezo_control.cli.verb import parse

DESCRIPTION = "run a node (plant, controller, ...), as `ros2 run piezo_control NAME`"
NODES = {
    "plant": "piezo_control.ros.nodes.plant",
    "controller": "piezo_control.ros.nodes.controller",
    "plant_managed": "piezo_control.ros.nodes.plant_managed",
    "controller_managed": "piezo_control.ros.nodes.controller_managed",
    "reference_generator": "piezo_control.ros.nodes.reference_generator",
    "recorder": "piezo_control.ros.nodes.recorder",
    "lockstep_loop": "piezo_control.ros.nodes.lockstep_loop",
    "loop": "piezo_control.ros.nodes.loop",
    "excitation": "piezo_control.ros.nodes.excitation",
}


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", choices=sorted(NODES))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="--ros-args ... as for ros2 run")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    node = importlib.import_module(NODES[args.name])
    code = node.main([args.name, *args.args])
    if code == 0:
        exit_now()
    return code


def exit_now() -> None:
    """End the process at once after a clean end of its nodes (their bags closed, their
    entities gone from the graph, rclpy shut down): the exit handlers run and the output is
    flushed, but not the interpreter's teardown of numba's compiled code and the modules, which
    took 1.5-3 s of the process's end (AMD EPYC, nproc 2)."""
    atexit._run_exitfuncs()
    sys.stdout.flush()
    sys.stderr.flush()
    os._exit(0)
