"""`piezo bench offline`: the offline closed loop's speed: one compiled loop, the same source
not compiled, a sweep of loops one after the other, and the batch (a thread a core)."""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
from dataclasses import replace

import numpy as np

from piezo_control.analysis.simulation import Scenario, simulate, simulate_batch
from piezo_control.cli.bench.common import PERIOD, demo_scenario, finish, timed
from piezo_control.plant.presets import PX300


def varied(size: int, duration: float) -> list[Scenario]:
    """N loops with mass, K_E and friction spread by +/-20 % and loads of 0..5 N."""
    rng = np.random.default_rng(1)
    base, p = demo_scenario(duration), PX300.model
    out = []
    for _ in range(size):
        f = rng.uniform(0.8, 1.2, 3)
        lugre = p.with_changes(mass=p.mass * f[0], force_per_volt=p.force_per_volt * f[1],
                               coulomb_force=p.coulomb_force * f[2])
        out.append(replace(base, preset=replace(PX300, model=lugre),
                           load_steps=[(0.5 * duration, float(rng.uniform(0.0, 5.0)))]))
    return out


def pure_python_seconds(duration: float) -> float:
    """CPU seconds of the scalar loop run as the Python source it is compiled from
    (NUMBA_DISABLE_JIT=1, in a process of its own: numba reads it at import)."""
    code = ("import time; from piezo_control.cli.bench.common import demo_scenario;"
            " from piezo_control.analysis.simulation import simulate; s = demo_scenario(%r);"
            " t = time.process_time(); simulate(s); print(time.process_time() - t)")
    done = subprocess.run([sys.executable, "-c", code % duration], capture_output=True,
                          text=True, check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    return float(done.stdout.split()[-1])


def run(args: argparse.Namespace) -> int:
    # The first call of each kernel compiles it or loads it from numba's cache: timed apart.
    batch = varied(args.batch, args.batch_duration)
    first_scalar = timed(lambda: simulate(demo_scenario(0.01)))[1]
    first_batch = timed(lambda: simulate_batch(batch[:2]))[1]
    # The scalar loop in CPU time, as the plant's: on a shared machine wall time measures the
    # other work too. The batch runs a thread a core, so its rate is samples per wall second
    # (samples per CPU second beside it: the same on one core).
    scalar_cpu, scalar_wall = timed(lambda: simulate(demo_scenario(args.duration)), 5)
    batch_cpu, batch_wall = timed(lambda: simulate_batch(batch), 3)
    sweep_cpu, sweep_wall = timed(lambda: [simulate(one) for one in batch])
    pure_duration = min(args.duration, 2.0)  # about 1 s of CPU a simulated second
    pure_cpu = pure_python_seconds(pure_duration)
    samples = round(args.duration / PERIOD)
    batch_samples = args.batch * round(args.batch_duration / PERIOD)
    threads = min(os.cpu_count() or 1, args.batch)  # simulate_batch's: one a core
    rows = [
        {"run": "one loop", "loops": 1, "threads": 1, "samples_per_s": samples / scalar_cpu,
         "samples_per_cpu_s": samples / scalar_cpu, "x_real_time": args.duration / scalar_cpu,
         "first_call_s": first_scalar, "target": "500x"},
        {"run": "naive: the same source not compiled (NUMBA_DISABLE_JIT=1)", "loops": 1,
         "threads": 1, "samples_per_s": round(pure_duration / PERIOD) / pure_cpu,
         "samples_per_cpu_s": round(pure_duration / PERIOD) / pure_cpu,
         "x_real_time": pure_duration / pure_cpu, "first_call_s": None, "target": "-"},
        {"run": f"naive sweep: {args.batch} loops in turn", "loops": args.batch, "threads": 1,
         "samples_per_s": batch_samples / sweep_wall,
         "samples_per_cpu_s": batch_samples / sweep_cpu,
         "x_real_time": args.batch * args.batch_duration / sweep_wall, "first_call_s": None,
         "target": "-"},
        {"run": f"batch of {args.batch}", "loops": args.batch, "threads": threads,
         "samples_per_s": batch_samples / batch_wall,
         "samples_per_cpu_s": batch_samples / batch_cpu,
         "x_real_time": args.batch * args.batch_duration / batch_wall,
         "first_call_s": first_batch, "target": "2e6 samples/s"},
    ]
    return finish("offline", rows, args.json, scalar_wall_s=scalar_wall)
