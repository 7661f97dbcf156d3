"""`piezo`: the package's command line, usable without a ROS install (ROS wheels suffice).

    piezo run NAME [--ros-args ...]        same as `ros2 run piezo_control NAME ...`
    piezo param list|get|set|describe ...  same as `ros2 param ...`
    piezo record [BAG] [--ros-args ...]    the recorder, as `ros2 bag record -o BAG`
    piezo bag repair BAG                   complete a bag left by a killed recorder

Adding a command: put ``name: "module:function"`` in COMMANDS; ``function(argv) -> int`` gets
the arguments after the command name and parses them itself (its own argparse parser).
"""

from __future__ import annotations

import argparse
import importlib
import sys

NODES = {
    "plant": "piezo_control.ros.nodes.plant",
    "controller": "piezo_control.ros.nodes.controller",
    "reference_generator": "piezo_control.ros.nodes.reference_generator",
    "recorder": "piezo_control.ros.nodes.recorder",
    "lockstep_loop": "piezo_control.ros.nodes.lockstep_loop",
}

COMMANDS = {
    "run": "piezo_control.cli.main:run_main",
    "param": "piezo_control.cli.param:main",
    "bag": "piezo_control.cli.bag:main",
    "demo": "piezo_control.cli.demo:main",
    "record": "piezo_control.cli.main:record_main",
    "analyze": "piezo_control.core.analysis:main",
    "identify": "piezo_control.core.identify:main",
    "reproduce": "piezo_control.cli.reproduce:main",
    "bench": "piezo_control.cli.bench:main",
}


def run_main(argv: list[str]) -> int:
    """`piezo run NAME [--ros-args ...]`: the node's main with the remaining arguments."""
    parser = argparse.ArgumentParser(prog="piezo run", description=run_main.__doc__)
    parser.add_argument("name", choices=sorted(NODES))
    parser.add_argument("args", nargs=argparse.REMAINDER, help="--ros-args ... as for ros2 run")
    args = parser.parse_args(argv)
    node = importlib.import_module(NODES[args.name])
    return node.main([args.name, *args.args])


def record_main(argv: list[str]) -> int:
    """`piezo record [BAG] [--ros-args ...]`: record the package's topics (parameter `topics`
    for others) into the bag directory BAG until SIGINT; BAG must not exist yet. Default BAG:
    recording_<YYYY_MM_DD-HH_MM_SS>; `ros2 param set /recorder output NEXT` switches bags."""
    split = argv.index("--ros-args") if "--ros-args" in argv else len(argv)
    parser = argparse.ArgumentParser(prog="piezo record", description=record_main.__doc__,
                                     epilog="--ros-args ... as for ros2 run, e.g."
                                            " -p topics:=[displacement,voltage_command]")
    parser.add_argument("bag", nargs="?", help="bag directory to create")
    args = parser.parse_args(argv[:split])
    ros_args = argv[split:] or ["--ros-args"]
    if args.bag:
        ros_args = [*ros_args, "-p", f"output:={args.bag}"]
    return importlib.import_module(NODES["recorder"]).main(["recorder", *ros_args])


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
