"""What every verb of `piezo` shares: its parser, named `piezo VERB` and described by the verb
module's docstring, with the arguments the module's ``add_arguments(parser)`` adds."""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path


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


def fail(message: str) -> int:
    """Say on one line of stderr what is wrong (a file, a path, a value): exit code 2."""
    print(f"error: {message}", file=sys.stderr)
    return 2


def output_directory(path: Path) -> str | None:
    """Make ``path`` (and its parents) for a verb's output; what is wrong if it cannot be made
    or written in, else None: said before the work, not after it."""
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as error:
        return f"{path}: cannot make this directory: {error.strerror or error}"
    if not os.access(path, os.W_OK | os.X_OK):
        return f"{path}: cannot write in this directory"
    return None
