"""Compiled functions written from declarations: their source text becomes a module file in the
compiled code's cache directory, and that file is imported.

numba's disk cache (``cache=True``) keys a function by its source file (here its module's name
and a hash of its contents, :mod:`.numba_adapter`), and loads a cached function back by
importing its module: a function that was compiled from a string would compile again in every
process. So the source goes into a real file, rewritten only when its text changes, and the
module is registered under its name, so that tracebacks and numba's messages show its lines.
The file lives beside the machine code, in the directory named by the hash of the core's
sources (:func:`piezo_control.numerics.jit.cache_dir`): the declarations it is written from are
among those sources, and every copy of them at any path writes the same files there.
"""

from __future__ import annotations

import importlib.util
import os
import sys
import tempfile
from collections.abc import Mapping
from pathlib import Path
from types import ModuleType

import numba

import piezo_control.numerics.jit  # noqa: F401  (it sets numba.config.CACHE_DIR, read below)

PREFIX = "piezo_control_generated_"  # of the generated modules' names, which are no package's


def source_directory() -> Path:
    """Where the generated sources go: beside numba's cache, else a temporary directory."""
    if numba.config.CACHE_DIR:
        return Path(numba.config.CACHE_DIR) / "generated"
    return Path(tempfile.gettempdir()) / f"piezo_control-generated-{os.getuid()}"


def write_once(path: Path, text: str) -> None:
    """``text`` into ``path`` unless it holds it already; atomic, for processes side by side."""
    try:
        if path.read_text() == text:
            return
    except OSError:
        pass
    path.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile("w", dir=path.parent, suffix=".tmp", delete=False) as out:
        out.write(text)
    os.replace(out.name, path)


def generated_module(name: str, source: str, names: Mapping[str, object]) -> ModuleType:
    """The module of ``source``, with ``names`` (the classes and functions it calls) as its
    globals; imported from a file of that text in :func:`source_directory`.

    Parameters
    ----------
    name : str
        The module's name after :data:`PREFIX`, and its file's stem: one per declaration.
    source : str
        Python source text; its compiled functions are decorated with ``compiled``.
    names : Mapping[str, object]
        The globals the source uses, set before it runs.

    Returns
    -------
    ModuleType
        The module, also in ``sys.modules`` (numba imports it to load a cached function).
    """
    module_name = PREFIX + name
    if module_name in sys.modules:
        return sys.modules[module_name]
    path = source_directory() / f"{module_name}.py"
    write_once(path, source)
    spec = importlib.util.spec_from_file_location(module_name, path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    module.__dict__.update(names)
    sys.modules[module_name] = module
    spec.loader.exec_module(module)
    return module
