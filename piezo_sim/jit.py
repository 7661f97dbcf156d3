"""The one decorator of the equations: numba's nopython compilation, cached on disk.

Every equation of the core (piezo_sim.lugre, stage, signal_chain; piezo_control.waveforms,
control_laws, simulation) is a plain function on floats and tuples, decorated once with
:data:`compiled`. The nodes, the offline loop and the batch all call those same functions.
No fastmath: the compiled code keeps IEEE semantics, so it gives the numbers the Python source
gives (``NUMBA_DISABLE_JIT=1`` runs that source as it is; the tests compare the two).
``cache=True`` keeps the machine code in __pycache__ (or numba's user cache where that is not
writable), so only the first start after an install or a change compiles.

numba checks a cached function against its own file only (numba 0.68), not against the files
of the functions it calls: after editing one of the core's modules, delete the ``*.nbi`` and
``*.nbc`` files under piezo_sim/ and piezo_control/ (or run with an empty NUMBA_CACHE_DIR),
or a caller in another module may keep the old code. An install replaces every file, so it
invalidates them all.
"""

from __future__ import annotations

import numba

compiled = numba.njit(cache=True)

#: The same for a kernel that runs long on arrays: it releases the GIL, so that threads run
#: several at once on the cores (piezo_control.simulation's batch of loops).
compiled_nogil = numba.njit(cache=True, nogil=True)
