"""The one decorator of the equations: numba's nopython compilation, cached on disk.

Every equation of the core (the plant's models and signal chain, the waveforms, the control
laws and layers, the offline loop) is a plain function on floats and tuples, decorated once
with :data:`compiled`. The nodes, the offline loop and the batch all call those same functions.
No fastmath: the compiled code keeps IEEE semantics, so it gives the numbers the Python source
gives (``NUMBA_DISABLE_JIT=1`` runs that source as it is; the tests compare the two).
``cache=True`` keeps the machine code on disk, so only the first start after an install or a
change compiles.

numba checks a cached function against its own file only (numba 0.68), not against the files
of the functions it calls, so an edit of one module could leave its callers in another module
running the old code. The cache therefore lives in a directory named by a hash of the core's
sources (``~/.cache/piezo_control/numba-<hash>``): any change of them starts a fresh one, and
those of other versions go once they are a month old (:func:`prune`). Inside it each function
is filed by its module's dotted name, not by its file's path as numba files it
(:mod:`.numba_adapter`): copies of the same sources at other paths (a colcon install, a clone)
share the compiled code. A ``NUMBA_CACHE_DIR`` or ``NUMBA_CACHE_LOCATOR_CLASSES`` of the user's
own is left as it is (and then holds those risks).
"""

from __future__ import annotations

import hashlib
import os
import shutil
import time
from pathlib import Path

import numba

from piezo_control.numerics import numba_adapter

# The rooms of piezo_control whose modules hold compiled functions (their sources key the cache).
COMPILED_ROOMS = ("numerics", "plant", "control", "references", "analysis")
STALE_CACHE = 30 * 86400.0  # [s] without a new entry: another version's cache is removed


def cache_dir() -> Path:
    """Where this version of the core keeps its compiled code: one directory per hash of the
    sources of the rooms that hold compiled code (the compiled code lives only there).

    Returns
    -------
    pathlib.Path
        ``$XDG_CACHE_HOME/piezo_control/numba-<hash>`` (``~/.cache`` without XDG_CACHE_HOME).
    """
    digest = hashlib.sha256()
    package = Path(__file__).resolve().parent.parent
    sources = [source for room in COMPILED_ROOMS for source in package.glob(f"{room}/**/*.py")]
    for source in sorted(sources):
        digest.update(str(source.relative_to(package)).encode())
        digest.update(source.read_bytes())
    base = Path(os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache")
    return base / "piezo_control" / f"numba-{digest.hexdigest()[:16]}"


def prune(current: Path, unused_for: float = STALE_CACHE) -> None:
    """Remove the cache directories of other versions of the core that got no new entry for
    ``unused_for`` seconds (one that is still in use only compiles again, once).

    Parameters
    ----------
    current : pathlib.Path
        This version's directory (:func:`cache_dir`), kept whatever its age.
    unused_for : float, optional
        Age [s] of a directory's last change past which it goes; 30 days by default.
    """
    for other in current.parent.glob("numba-*"):
        if other != current and time.time() - other.stat().st_mtime > unused_for:
            shutil.rmtree(other, ignore_errors=True)


# Before the first decorator below: numba picks each function's cache place when decorated.
if "NUMBA_CACHE_DIR" not in os.environ:
    try:
        _cache = cache_dir()  # hashes every source file: once
        _cache.mkdir(parents=True, exist_ok=True)
        numba.config.CACHE_DIR = str(_cache)
        if "NUMBA_CACHE_LOCATOR_CLASSES" not in os.environ:
            numba_adapter.install()
        prune(_cache)
    except OSError:  # no writable home: numba's own places (beside the sources, or none)
        pass

#: The decorator of every equation: numba's nopython compilation, cached on disk.
compiled = numba.njit(cache=True)

#: The same for a kernel that runs long on arrays: it releases the GIL, so that threads run
#: several at once on the cores (piezo_control.analysis.simulation's batch of loops).
compiled_nogil = numba.njit(cache=True, nogil=True)
