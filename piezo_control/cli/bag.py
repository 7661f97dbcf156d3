"""`piezo bag repair BAG`: make a bag left by a killed recorder complete again (bag.repair)."""

from __future__ import annotations

import argparse

from piezo_control.bags import bag


def main(argv: list[str]) -> int:
    parser = argparse.ArgumentParser(prog="piezo bag", description=__doc__)
    commands = parser.add_subparsers(dest="command", required=True)
    repair = commands.add_parser(
        "repair", help="rewrite the intact messages of a killed recording as a complete bag")
    repair.add_argument("bag", help="the bag directory (holding metadata.yaml and one .mcap)")
    args = parser.parse_args(argv)
    try:
        counts = bag.repair(args.bag)
    except (FileNotFoundError, ValueError) as error:
        print(f"error: {error}")
        return 1
    for topic, count in sorted(counts.items()):
        print(f"{topic}: {count}")
    print(f"repaired {args.bag}: {sum(counts.values())} messages")
    return 0
