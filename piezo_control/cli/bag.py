"""`piezo bag repair BAG`: make a bag left by a killed recorder complete again (bags.repair)."""

from __future__ import annotations

import argparse

from piezo_control.cli.verb import parse
from piezo_control.dependencies import BAGS, require

DESCRIPTION = "complete a bag left by a killed recorder (`piezo bag repair BAG`)"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    commands = parser.add_subparsers(dest="command", required=True)
    repair = commands.add_parser(
        "repair", help="rewrite the intact messages of a killed recording as a complete bag")
    repair.add_argument("bag", help="the bag directory (holding metadata.yaml and one .mcap)")


def main(argv: list[str] | None = None) -> int:
    args = parse(__name__, argv)
    require(*BAGS, for_="piezo bag")
    from piezo_control.bags.repair import repair

    try:
        counts = repair(args.bag)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}")
        return 1
    for topic, count in sorted(counts.items()):
        print(f"{topic}: {count}")
    print(f"repaired {args.bag}: {sum(counts.values())} messages")
    return 0
