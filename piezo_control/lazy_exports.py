"""A package's public names imported from their modules on first use (PEP 562), so that
importing the package, or one module of it, loads none of the others: the ROS shell's nodes
load only their own modules, the bags' codec no mcap, the offline metrics no compiled loop.

Stateless: each look-up goes to the module through ``sys.modules``, and nothing is cached in
the package.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from typing import Any


def lazy_exports(package: str, exports: Mapping[str, tuple[str, ...]], namespace: dict[str, Any],
                 ) -> tuple[list[str], Callable[[str], Any], Callable[[], list[str]]]:
    """``__all__``, ``__getattr__`` and ``__dir__`` of a package whose public names are
    imported from their modules on first use.

    Parameters
    ----------
    package : str
        The package's ``__name__``.
    exports : mapping of str to tuple of str
        Each module's public names, by module name relative to the package.
    namespace : dict
        The package's ``globals()``, for ``__dir__``.

    Returns
    -------
    tuple
        ``(__all__, __getattr__, __dir__)`` for the package to bind.
    """
    module_of = {name: module for module, names in exports.items() for name in names}
    names = sorted(module_of)

    def attribute(name: str) -> Any:
        """A name of ``__all__``, from its module (imported if it is not yet)."""
        module = module_of.get(name)
        if module is None:
            raise AttributeError(f"module {package!r} has no attribute {name!r}")
        return getattr(importlib.import_module(f"{package}.{module}"), name)

    def listing() -> list[str]:
        """The package's own names and those of ``__all__``."""
        return sorted({*namespace, *names})

    return names, attribute, listing
