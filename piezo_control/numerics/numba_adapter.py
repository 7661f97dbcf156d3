"""What the package needs of numba beyond its public API, all of it here (numba 0.68).

numba files a function's cache, with ``NUMBA_CACHE_DIR`` set, under a subdirectory named by a
hash of its source file's absolute directory (``numba.core.caching.UserProvidedCacheLocator``):
a second copy of the same sources at another path (a colcon install, a fresh clone) finds none of
the first copy's machine code and compiles it all again. :class:`SourcesKeyedLocator` files
piezo_control's functions by their module's dotted name instead, inside the directory that is
already named by the hash of the sources (:func:`piezo_control.numerics.jit.cache_dir`), and
stamps each with a hash of its file's contents, never its path or time. The rest of numba's key
(signature, CPU, bytecode, numba and Python versions) is kept as it is.

numba takes such a class through ``numba.config.CACHE_LOCATOR_CLASSES`` (the environment's
``NUMBA_CACHE_LOCATOR_CLASSES``: dotted class paths tried in turn, numba's own by their names in
``numba.core.caching``) and asks it for the methods of ``numba.core.caching._CacheLocator`` and its
``_py_file``, none of them documented. ``test/test_core_numba_adapter.py`` checks them against the
installed numba and fails naming what changed; at run time a numba without that setting keeps its
own locators (each path then compiles once, as numba does by itself).
"""

from __future__ import annotations

import functools
import hashlib
import os
import tempfile
from pathlib import Path
from types import FunctionType

from numba.core import caching, config

PACKAGE = Path(__file__).resolve().parent.parent  # piezo_control/ of this copy


@functools.cache
def content_hash(path: str, mtime_ns: int, size: int) -> str:
    """SHA-256 of a file's bytes; ``mtime_ns`` and ``size`` only renew the memo on a change."""
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


class SourcesKeyedLocator:
    """numba's cache locator for piezo_control's compiled functions: ``<CACHE_DIR>/<module>``,
    stamped by the contents of the function's source file.

    Parameters
    ----------
    py_func : function
        The decorated Python function.
    py_file : str
        Its source file (a module of this package, or a generated one in the cache directory).
    """

    def __init__(self, py_func: FunctionType, py_file: str) -> None:
        self._py_file = py_file  # numba reads it to place a warning that a function cannot cache
        self._lineno = py_func.__code__.co_firstlineno
        self._cache_path = os.path.join(config.CACHE_DIR, py_func.__module__)

    @classmethod
    def from_function(cls, py_func: FunctionType, py_file: str) -> SourcesKeyedLocator | None:
        """The locator of ``py_func``, or None for a function that is not piezo_control's (the
        next locator of numba's list then takes it) or without a writable cache directory."""
        if not config.CACHE_DIR or not os.path.isfile(py_file):
            return None
        source = Path(py_file).resolve()
        if not (source.is_relative_to(PACKAGE) or source.is_relative_to(
                Path(config.CACHE_DIR).resolve())):
            return None
        locator = cls(py_func, py_file)
        try:
            locator.ensure_cache_path()
        except OSError:
            return None
        return locator

    def ensure_cache_path(self) -> None:
        """Create the cache directory and check that it takes a file."""
        os.makedirs(self._cache_path, exist_ok=True)
        tempfile.TemporaryFile(dir=self._cache_path).close()

    def get_cache_path(self) -> str:
        """The directory of the function's index and data files."""
        return self._cache_path

    def get_source_stamp(self) -> str:
        """The hash of the source file's contents: a copy elsewhere has the same."""
        status = os.stat(self._py_file)
        return content_hash(self._py_file, status.st_mtime_ns, status.st_size)

    def get_disambiguator(self) -> str:
        """The function's first line, which tells apart functions of one name in one file."""
        return str(self._lineno)


def locator_classes() -> str | None:
    """The value of ``numba.config.CACHE_LOCATOR_CLASSES`` that puts :class:`SourcesKeyedLocator`
    before numba's own locators; None if this numba has no such setting or default list."""
    defaults = getattr(getattr(caching, "CacheImpl", None), "_locator_classes", None)
    if not hasattr(config, "CACHE_LOCATOR_CLASSES") or not defaults:
        return None
    own = f"{SourcesKeyedLocator.__module__}.{SourcesKeyedLocator.__qualname__}"
    return ",".join([own, *(locator.__name__ for locator in defaults)])


def install() -> bool:
    """Let numba file piezo_control's functions by :class:`SourcesKeyedLocator` from now on.

    Returns
    -------
    bool
        False where this numba takes no locator classes (its own locators stay).
    """
    value = locator_classes()
    if value is None:
        return False
    config.CACHE_LOCATOR_CLASSES = value
    return True
