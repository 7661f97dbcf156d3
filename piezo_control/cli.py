"""`piezo`: the package's command line, usable without a ROS install (ROS wheels suffice).

    piezo run NAME [--ros-args ...]        same as `ros2 run piezo_control NAME ...`
    piezo param list|get|set|describe ...  same as `ros2 param ...`
    piezo bag repair BAG                   complete a bag left by a killed recorder

Adding a command: put ``name: "module:function"`` in COMMANDS; ``function(argv) -> int`` gets
the arguments after the command name and parses them itself (its own argparse parser).
"""

from __future__ import annotations

import argparse
import importlib
import sys

NODES = {
    "plant": "piezo_control.nodes.plant",
    "controller": "piezo_control.nodes.controller",
    "reference_generator": "piezo_control.nodes.reference_generator",
    "recorder": "piezo_control.nodes.recorder",
}

COMMANDS = {
    "run": "piezo_control.cli:run_main",
    "param": "piezo_control.cli_param:main",
    "bag": "piezo_control.cli_bag:main",
    "demo": "piezo_control.demo:main",
    "record": "piezo_control.nodes.recorder:main",
    "analyze": "piezo_control.analyze:main",
    "identify": "piezo_control.identify:main",
    "reproduce": "piezo_control.reproduce:main",
    "bench": "piezo_control.bench:main",
}


def run_main(argv: list[str]) -> int:
    """`piezo run NAME [--ros-args ...]`: the node's main with the remaining arguments."""
    parser = argparse.ArgumentParser(prog="piezo run", description=run_main.__doc__)
    parser.add_argument("name", choices=sorted(NODES))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="--ros-args ... as for ros2 run")
    args = parser.parse_args(argv)
    node = importlib.import_module(NODES[args.name])
    return node.main([args.name, *args.args])


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="piezo", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("command", choices=sorted(COMMANDS))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the command")
    args = parser.parse_args(argv)
    module, function = COMMANDS[args.command].split(":")
    return getattr(importlib.import_module(module), function)(args.args)


if __name__ == "__main__":
    sys.exit(main())
