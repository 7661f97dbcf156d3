"""What every verb of `piezo` shares: its parser, named `piezo VERB` and described by the verb
module's docstring, with the arguments the module's ``add_arguments(parser)`` adds."""

from __future__ import annotations

import argparse
import sys


def parser(module_name: str) -> argparse.ArgumentParser:
    """The parser of the verb module ``module_name`` (piezo_control.cli.VERB)."""
    module = sys.modules[module_name]
    verb = module_name.rsplit(".", 1)[-1]
    result = argparse.ArgumentParser(prog=f"piezo {verb}", description=module.__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    module.add_arguments(result)
    return result


def parse(module_name: str, argv: list[str] | None) -> argparse.Namespace:
    return parser(module_name).parse_args(argv)
