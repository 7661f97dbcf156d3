"""`piezo`: the package's command line, usable without a ROS install (ROS wheels suffice).

Each verb is the module piezo_control.cli.VERB, with a one-line DESCRIPTION, ``add_arguments
(parser)`` and ``main(argv) -> int``, which gets the arguments after the verb. Adding a verb:
write that module and put its name in VERBS. `piezo --help` imports every verb module for its
DESCRIPTION: at their top they import only the standard library, so that the help comes at once
and without ROS; ``add_arguments`` and ``main`` import what the verb needs.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from types import ModuleType

DESCRIPTION = "The package's command line, usable without a ROS install (ROS wheels suffice)."
VERBS = ("run", "param", "record", "bag", "analyze", "identify", "tune", "reproduce", "bench",
         "demo")


def verb_module(name: str) -> ModuleType:
    return importlib.import_module(f"piezo_control.cli.{name}")


def build_parser() -> argparse.ArgumentParser:
    """`piezo VERB ...`, its help listing every verb of VERBS with its description."""
    listing = "\n".join(f"  {name:<10} {verb_module(name).DESCRIPTION}" for name in VERBS)
    parser = argparse.ArgumentParser(
        prog="piezo", description=DESCRIPTION,
        epilog=f"verbs:\n{listing}\n\n`piezo VERB --help` gives the verb's arguments.",
        formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("verb", choices=VERBS, metavar="VERB", help="one of the verbs below")
    parser.add_argument("args", nargs=argparse.REMAINDER, help="arguments of the verb")
    return parser


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return verb_module(args.verb).main(args.args)


if __name__ == "__main__":
    sys.exit(main())
