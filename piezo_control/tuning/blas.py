"""One BLAS thread while the tune fits: its least squares are small (thousands x six), and
OpenBLAS' threads on a shared two-CPU host make each 10-30 times slower than one thread."""

from __future__ import annotations

import ctypes
import glob
import os
from collections.abc import Iterator
from contextlib import contextmanager


def _openblas() -> ctypes.CDLL | None:
    """numpy's bundled OpenBLAS, or None (another BLAS: left as it is)."""
    import numpy

    libs = os.path.join(os.path.dirname(os.path.dirname(numpy.__file__)), "numpy.libs")
    for path in glob.glob(os.path.join(libs, "libscipy_openblas*.so*")):
        library = ctypes.CDLL(path)
        if hasattr(library, "scipy_openblas_set_num_threads64_"):
            return library
    return None


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Within: numpy's OpenBLAS on one thread; after: as many as before."""
    library = _openblas()
    if library is None:
        yield
        return
    before = library.scipy_openblas_get_num_threads64_()
    library.scipy_openblas_set_num_threads64_(1)
    try:
        yield
    finally:
        library.scipy_openblas_set_num_threads64_(before)
