"""The law's first sample on the wall clock loads no compiled code: numba loads a function at
its first call (10-30 ms from its disk cache, longer to compile), and a controller that hears
its first subscriber meanwhile skips the samples that come, its start ramp running on."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# In a fresh interpreter: in this one other tests have loaded the functions already.
FIRST_SAMPLES = """
import json
import time
from numba.core.dispatcher import Dispatcher
from piezo_control.control.runtime import ControllerRuntime

heard = False
runtime = ControllerRuntime.of(
    {"mode": "pi", "feedforward": "none", "learning": "none", "start_ramp": 0.1},
    sim_time=False, clock=time.monotonic, listening=lambda: heard)

def sample(k):
    runtime.on_reference(k * 1_000_000, ["stage"], [[50e-6], [0.0], [0.0]])
    return runtime.on_displacement(k * 1_000_000, ["stage"], [0.0])[1]

unheard = [sample(k) for k in range(1, 4)]
loaded = []  # a dispatcher's call without a matching overload: a load or a compile
load = Dispatcher._compile_for_args
def recorded(self, *args, **kws):
    loaded.append(self.py_func.__qualname__)
    return load(self, *args, **kws)
Dispatcher._compile_for_args = recorded
heard = True
print(json.dumps([unheard, [sample(k) for k in range(4, 9)], loaded]))
"""


def test_the_laws_first_samples_and_their_start_ramp_load_nothing():
    done = subprocess.run([sys.executable, "-c", FIRST_SAMPLES], cwd=ROOT, capture_output=True,
                          text=True, timeout=120, check=True)
    unheard, heard, loaded = json.loads(done.stdout)
    assert unheard == [0.0] * 3  # the law waits at 0 V
    assert heard[0] == 0.0 and 0.0 < heard[1] < heard[2] < heard[3] < heard[4]  # on the ramp
    assert loaded == []
