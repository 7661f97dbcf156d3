"""`piezo bench loop|storm|join|plant|offline|lockstep`: the timing figures of
docs/performance.md (storm, join: of docs/safety.md).

Each prints a table and writes it as JSON (``--json``, default ``bench_<name>.json``), and runs
the naive way beside the package's: the default SingleThreadedExecutor instead of the
EventsExecutor (loop, storm, lockstep), plain backward Euler with 10 sub-steps instead of the
extrapolated integrator (plant), one scalar loop after the other instead of the batch (offline),
Fast DDS's default shared memory instead of the nodes' UDP (join).
Figures are measured, never asserted: the tests only run short versions.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import re
import subprocess
import sys
import tempfile
import time
from collections.abc import Callable, Iterator, Sequence
from contextlib import AbstractContextManager, ExitStack, contextmanager
from dataclasses import replace
from pathlib import Path
from typing import Any

import numpy as np

from piezo_control.core.simulation import Scenario, simulate, simulate_batch
from piezo_control.core.waveforms import Waveform
from piezo_sim.jit import compiled
from piezo_sim.lugre import (
    LuGreConstants,
    applied_force,
    frozen_step,
    frozen_terms,
    step_constants,
)
from piezo_sim.presets import PRESETS, PX300
from piezo_sim.signal_chain import ChainConstants, actuator_voltage
from piezo_sim.stage import Stage, State

PERIOD = 1e-3  # [s]
NAIVE_SUBSTEPS = 10  # plain backward Euler: 0.08 % on Fig. 2 (piezo_sim.stage's docstring)
WARMUP = 2.0  # [s] of a running loop before the loop benchmark measures
QUIET = 5.0  # [s] of the loop measured before a storm, to compare with
# [s] between the storm's client joining the graph and its first set: over shared memory a
# node's arrival alone stopped displacement at the controller for 0.33 s (docs/safety.md).
JOIN = 3.0
JOIN_STAY = 3.0  # [s] a joining client of bench_join stays, then 1 s until the next one
JOIN_HOGS = 2  # normal-priority busy processes beside bench_join's loop
STALL = 0.1  # [s] without commands after which the plant's watchdog applies 0 V
STORM_RATE = 200.0  # [1/s] atomic parameter sets (issue 5's storm)
STORM_FACTORS = (0.5, 0.75, 1.0, 1.25)  # the storm's kp values, times the running kp
# The demo's adaptive gains (config/px300_demo.yaml), the loop the offline figures run.
ADAPTIVE = dict(mode="adaptive", voltage_min=-7.5, voltage_max=7.5, regressor="desired",
                ke_initial=10.431, theta0_initial=8.149, theta1_initial=651958.0,
                theta2_initial=16.299, k1=300.0, k2=100.0, beta_0=1e4, beta_3=1e5,
                sgn_width=1e-3, velocity_cutoff=100.0)


def scenario(duration: float) -> Scenario:
    return Scenario(PX300, ADAPTIVE, Waveform("sine", 50e-6, 0.0, 1.0), duration)


def machine() -> dict[str, Any]:
    """What the figures came from."""
    model = next((line.split(":", 1)[1].strip() for line in Path("/proc/cpuinfo").read_text()
                  .splitlines() if line.startswith("model name")), platform.processor())
    try:
        from importlib.metadata import version

        rclpy_version = version("ros-jazzy-rclpy")
    except Exception:  # noqa: BLE001 - any packaging trouble: just say so
        rclpy_version = "unknown"
    return {"nproc": os.cpu_count(), "cpu": model, "python": platform.python_version(),
            "rclpy": rclpy_version, "numpy": np.__version__,
            "load_average": os.getloadavg()}  # other work on the machine skews the figures


def print_table(title: str, rows: Sequence[dict[str, Any]]) -> None:
    print(f"\n{title}")
    keys = list(rows[0])
    cells = [[f"{row[k]:.4g}" if isinstance(row[k], float) else str(row[k]) for k in keys]
             for row in rows]
    widths = [max(len(k), *(len(c[i]) for c in cells)) for i, k in enumerate(keys)]
    print("  ".join(k.rjust(w) for k, w in zip(keys, widths)))
    print("  ".join("-" * w for w in widths))
    for c in cells:
        print("  ".join(v.rjust(w) for v, w in zip(c, widths)))


def finish(name: str, rows: list[dict[str, Any]], path: Path | None, **extra: Any) -> int:
    print_table(f"piezo bench {name}", rows)
    path = path or Path(f"bench_{name}.json")
    path.write_text(json.dumps({"benchmark": name, "machine": machine(), "rows": rows, **extra},
                               indent=2))
    print(f"\nwritten to {path}")
    return 0


# --- plant -----------------------------------------------------------------------------------

def cpu_per_period(step: Callable[[float], None], periods: int) -> float:
    """CPU microseconds per simulated period, driving a 1 Hz full-range sine command."""
    commands = [5.0 * np.sin(2.0 * np.pi * k * PERIOD) for k in range(periods)]
    start = time.process_time()
    for u in commands:
        step(u)
    return (time.process_time() - start) / periods * 1e6


@compiled
def naive_period(p: tuple[float, ...], chain: tuple[bool | float, ...], state: State,
                 command: float, load: float) -> State:
    """Stage.step's period (plain tuples in, as piezo_sim.stage.stage_step's) with plain
    backward Euler, NAIVE_SUBSTEPS sub-steps, no extrapolation: the rows compare the
    integrators only."""
    lugre = LuGreConstants(*p)
    constants = step_constants(lugre, PERIOD / NAIVE_SUBSTEPS)
    force = applied_force(lugre, actuator_voltage(ChainConstants(*chain), command), load)
    x, v, z = state
    for _ in range(NAIVE_SUBSTEPS):
        x, v, z = frozen_step(constants, x, v, z, frozen_terms(lugre, x, v, z, force))
    return x, v, z


def naive_step(stage: Stage) -> Callable[[float], None]:
    """Stage.step and Stage.measure with :func:`naive_period` in place of the integrator."""
    p, chain = tuple(stage.params.constants), tuple(stage.chain.constants)

    def step(command: float) -> None:
        stage.state = naive_period(p, chain, stage.state, command, stage.load_force)
        stage.measure()
    return step


def bench_plant(args: argparse.Namespace) -> int:
    rows = []
    for name, preset in sorted(PRESETS.items()):
        stage = Stage(preset)

        def ours(command: float, stage: Stage = stage) -> None:
            stage.step(command, PERIOD)
            stage.measure()

        rows.append({"preset": name, "integrator": f"extrapolated BE x{preset.substeps}",
                     "us_per_period": cpu_per_period(ours, args.periods), "target_us": 20.0})
        rows.append({"preset": name, "integrator": f"naive BE x{NAIVE_SUBSTEPS}",
                     "us_per_period": cpu_per_period(naive_step(Stage(preset)), args.periods),
                     "target_us": 20.0})
    return finish("plant", rows, args.json)


# --- offline ---------------------------------------------------------------------------------

def varied(size: int, duration: float) -> list[Scenario]:
    """N loops with mass, K_E and friction spread by +/-20 % and loads of 0..5 N."""
    rng = np.random.default_rng(1)
    base, p = scenario(duration), PX300.lugre
    out = []
    for _ in range(size):
        f = rng.uniform(0.8, 1.2, 3)
        lugre = p.with_changes(mass=p.mass * f[0], force_per_volt=p.force_per_volt * f[1],
                               coulomb_force=p.coulomb_force * f[2])
        out.append(replace(base, preset=replace(PX300, lugre=lugre),
                           load_steps=[(0.5 * duration, float(rng.uniform(0.0, 5.0)))]))
    return out


def timed(run: Callable[[], object], repeats: int = 1) -> tuple[float, float]:
    """Median (CPU seconds of the process, its threads included; wall seconds) of run()."""
    cpu, wall = [], []
    for _ in range(repeats):
        cpu0, wall0 = time.process_time(), time.perf_counter()
        run()
        cpu.append(time.process_time() - cpu0)
        wall.append(time.perf_counter() - wall0)
    return float(np.median(cpu)), float(np.median(wall))


def pure_python_seconds(duration: float) -> float:
    """CPU seconds of the scalar loop run as the Python source it is compiled from
    (NUMBA_DISABLE_JIT=1, in a process of its own: numba reads it at import)."""
    code = ("import time; from piezo_control.cli import bench; s = bench.scenario(%r);"
            " t = time.process_time(); bench.simulate(s); print(time.process_time() - t)")
    done = subprocess.run([sys.executable, "-c", code % duration], capture_output=True,
                          text=True, check=True, env={**os.environ, "NUMBA_DISABLE_JIT": "1"})
    return float(done.stdout.split()[-1])


def bench_offline(args: argparse.Namespace) -> int:
    # The first call of each kernel compiles it or loads it from numba's cache: timed apart.
    batch = varied(args.batch, args.batch_duration)
    first_scalar = timed(lambda: simulate(scenario(0.01)))[1]
    first_batch = timed(lambda: simulate_batch(batch[:2]))[1]
    # The scalar loop in CPU time, as the plant's: on a shared machine wall time measures the
    # other work too. The batch runs a thread a core, so its rate is samples per wall second
    # (samples per CPU second beside it: the same on one core).
    scalar_cpu, scalar_wall = timed(lambda: simulate(scenario(args.duration)), 5)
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


# --- lockstep --------------------------------------------------------------------------------

@contextmanager
def environment(**values: str) -> Iterator[None]:
    saved = {key: os.environ.get(key) for key in values}
    os.environ.update(values)
    try:
        yield
    finally:
        for key, value in saved.items():
            if value is None:
                os.environ.pop(key, None)
            else:
                os.environ[key] = value


def lockstep_row(label: str, scene: Scenario, executor: str, session_per_run: bool,
                 composed: bool = True) -> dict[str, Any]:
    """One lockstep run; its x real time (the plant's episode) and the wall time around it:
    the parameter calls and the recorder's bag switch of a session, or with a session per
    run, also the processes' start-up, the warm-up and the shutdown."""
    from piezo_control.ros.session import LockstepSession

    log_dir = Path(tempfile.mkdtemp(prefix=f"piezo_bench_lockstep_{executor}_"))
    with environment(PIEZO_EXECUTOR=executor):
        started = time.monotonic()
        with LockstepSession(scene, log_dir, composed=composed) as session:
            if not session_per_run:
                started = time.monotonic()
            try:
                session.run(scene, log_dir / "bag")
            except RuntimeError as error:  # timeouts: reported in the table, not fatal here
                print(f"{label}: {error}", flush=True)
            ran = time.monotonic()
            summary = session.summary
        wall = (time.monotonic() if session_per_run else ran) - started
    assert summary is not None  # run() raises before the episode's end otherwise
    return {"way": label, "sim_s": scene.duration, "episode_wall_s": summary.wall_time,
            "x_real_time": scene.duration / summary.wall_time, "timeouts": summary.timeouts,
            "overhead_per_run_s": wall - summary.wall_time, "target": "3x"}


def unrecorded_lockstep_row(scene: Scenario) -> dict[str, Any]:
    """One episode of lockstep_loop alone (no recorder, no session): what recording costs."""
    from piezo_control.ros.processes import node_command, write_params_file
    from piezo_control.ros.session import node_parameters

    values = node_parameters(scene)
    values["plant"].update(lockstep_start="on_peers", lockstep_subscribers=1)
    params = write_params_file(
        Path(tempfile.mkdtemp(prefix="piezo_bench_lockstep_")) / "parameters.yaml", values)
    started = time.monotonic()
    result = subprocess.run(node_command("lockstep_loop", ["--params-file", str(params)]),
                            capture_output=True, text=True, stdin=subprocess.DEVNULL,
                            timeout=120 + 100 * scene.duration)
    wall = time.monotonic() - started
    found = re.search(r"lockstep: (\d+) samples, (\d+) timeouts, ([0-9.]+) s", result.stdout)
    if result.returncode != 0 or found is None:
        raise RuntimeError(f"lockstep_loop failed ({result.returncode}): {result.stderr[-2000:]}")
    episode = float(found[3])
    return {"way": "lockstep_loop alone, nothing recorded", "sim_s": scene.duration,
            "episode_wall_s": episode, "x_real_time": scene.duration / episode,
            "timeouts": int(found[2]), "overhead_per_run_s": wall - episode, "target": "3x"}


def bench_lockstep(args: argparse.Namespace) -> int:
    scene = scenario(args.duration)
    rows = [lockstep_row("composed (lockstep_loop) + recorder, runs through one session", scene,
                         "events", False),
            lockstep_row("three node processes + recorder, one session", scene, "events", False,
                         composed=False),
            unrecorded_lockstep_row(scene),
            lockstep_row("naive: SingleThreadedExecutor, three processes", scene, "single", False,
                         composed=False),
            lockstep_row("naive: new processes per run", scene, "events", True)]
    return finish("lockstep", rows, args.json)


# --- loop ------------------------------------------------------------------------------------

def cpu_seconds(pid: int) -> float:
    fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")  # utime + stime


def peak_rss_mb(pid: int) -> float:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmHWM:"):
            return int(line.split()[1]) / 1024.0
    return float("nan")


def loop_statistics(ticks: np.ndarray, arrivals: np.ndarray, start: float,
                    end: float) -> dict[str, Any]:
    """Rate, period deviation, latency and stale share of the samples taken in [start, end).

    Float64 commands carry no stamp, so each command is charged to the last sample taken before
    it arrived: the latency is that of the freshest possible pairing (a lower bound when the
    controller falls behind), and a sample is stale if no command came in the period after the
    previous one, which is what the plant's own stale count sees. (Counting commands against
    samples instead mispairs the whole run after a single lost message.)
    """
    inside = np.flatnonzero((ticks >= start) & (ticks < end))
    t = ticks[inside]
    in_window = np.count_nonzero((arrivals >= start) & (arrivals < end))
    charged = np.searchsorted(ticks, arrivals, side="right") - 1
    mine = (charged >= inside[0]) & (charged <= inside[-1])
    latency = arrivals[mine] - ticks[charged[mine]]
    stale = np.bincount(charged[charged >= 0], minlength=ticks.size)[inside[1:] - 1] == 0
    deviation = np.abs(np.diff(t) - PERIOD) * 1e3
    latency = latency * 1e3
    # Gaps between commands at the plant, whether the controller or the plant stalled: after
    # STALL the plant's watchdog applies 0 V.
    gaps = np.diff(np.sort(arrivals[(arrivals >= start) & (arrivals < end)]))
    return {"rate_hz": (t.size - 1) / (t[-1] - t[0]),
            "period_dev_p50_ms": float(np.percentile(deviation, 50)),
            "period_dev_p99_ms": float(np.percentile(deviation, 99)),
            "period_dev_max_ms": float(deviation.max()),
            "latency_p50_ms": float(np.percentile(latency, 50)),
            "latency_p99_ms": float(np.percentile(latency, 99)),
            "latency_max_ms": float(latency.max()),
            "stale_pct": 100.0 * float(np.mean(stale)),
            "longest_command_gap_ms": 1e3 * float(gaps.max(initial=0.0)),
            "stalls_over_100ms": int(np.count_nonzero(gaps >= STALL)),
            "commands_per_sample": in_window / t.size}


def cpu_times() -> tuple[int, int]:
    """(steal, total) clock ticks of the whole machine since boot (/proc/stat)."""
    fields = [int(v) for v in Path("/proc/stat").read_text().split("\n", 1)[0].split()[1:]]
    return fields[7], sum(fields[:8])  # user nice system idle iowait irq softirq steal


@contextmanager
def busy_processes(count: int) -> Iterator[None]:
    """``count`` processes that each keep a CPU busy at normal priority, for the block."""
    hogs = [subprocess.Popen([sys.executable, "-c", "while True: pass"],
                             stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
            for _ in range(count)]
    try:
        yield
    finally:
        for hog in hogs:
            hog.kill()
            hog.wait()


def measure_loop(duration: float, executor: str, busy: int, log_dir: Path,
                 realtime: bool = True,
                 activity: Callable[[], AbstractContextManager[Callable[[float], dict[str, Any]]]]
                 | None = None) -> dict[str, Any]:
    """One row of the loop benchmark: the loop run for ``duration`` seconds after its warm-up,
    beside ``busy`` busy processes (busy_processes).
    With ``activity``: the loop's figures of QUIET seconds (at most ``duration``) come as
    ``before_*``; then ``activity()`` is entered (a client joins the graph) and its first JOIN
    seconds come as ``join_*``; then the activity runs for the duration (its figures join the
    row) and the row's main figures are of that."""
    from sensor_msgs.msg import JointState

    from piezo_control.ros.client import RosClient
    from piezo_control.ros.processes import config_file, running

    params = ["--params-file", str(config_file("px300_demo.yaml"))]
    timing = log_dir / f"timing_{executor}_{int(realtime)}_{busy}.npz"
    nodes = [("plant", [*params, "-p", f"timing_output:={timing}"]),
             ("reference_generator", params), ("controller", params)]
    # A domain of its own unless one is set: another loop on the machine (a test, a demo) on
    # the same domain would answer this plant too (seen: 1.3 commands per sample).
    domain = os.environ.get("ROS_DOMAIN_ID") or str(201 + os.getpid() % 30)
    with busy_processes(busy), \
            environment(PIEZO_EXECUTOR=executor, PIEZO_REALTIME=str(int(realtime)),
                        ROS_DOMAIN_ID=domain), \
            running(nodes, log_dir=log_dir) as processes:
        # Started once a sample comes (the plant samples once a command has come; a
        # waiting controller repeats its 0 V, so a command alone says nothing): the graph's
        # counts can still hold the previous case's endpoints (then a slow start-up was
        # measured from its import on, and the plant, stopped before it ran, wrote no
        # timing file).
        client, samples = RosClient("piezo_bench"), []
        try:
            client.node.create_subscription(JointState, "/displacement", samples.append, 10)
            if not client.spin_until(lambda: len(samples) > 0, 60.0):
                raise RuntimeError(f"loop did not start; see {log_dir}")
        finally:
            client.close()
        time.sleep(WARMUP)
        with ExitStack() as stack:
            quiet_start = time.monotonic()
            if activity is not None:
                time.sleep(min(QUIET, duration))
            join_start = time.monotonic()
            run = None if activity is None else stack.enter_context(activity())
            if run is not None:
                time.sleep(max(0.0, join_start + JOIN - time.monotonic()))
            load_average = os.getloadavg()[0]
            cpu0 = [cpu_seconds(p.pid) for p in processes]
            steal0, total0 = cpu_times()
            start = time.monotonic()
            extra = {} if run is None else run(duration)
            time.sleep(max(0.0, start + duration - time.monotonic()))
            end = time.monotonic()
            steal1, total1 = cpu_times()
            cpu = [(cpu_seconds(p.pid) - c) / (end - start) for p, c in zip(processes, cpu0)]
            rss = [peak_rss_mb(p.pid) for p in processes]
    data = np.load(timing)
    row: dict[str, Any] = {"executor": executor, "realtime": realtime,
                           "load": f"{busy} core{'s' * (busy > 1)} busy" if busy else "idle"}
    row.update(loop_statistics(data["ticks"], data["arrivals"], start, end))
    if activity is not None:
        for window, (first, last) in (("before", (quiet_start, join_start)),
                                      ("join", (join_start, start))):
            figures = loop_statistics(data["ticks"], data["arrivals"], first, last)
            row.update({f"{window}_{key}": figures[key] for key in ("stale_pct", "latency_p99_ms")})
        row.update(extra)
    for (name, _), share, peak in zip(nodes, cpu, rss):
        row[f"cpu_{name}_pct"] = 100.0 * share
        row[f"rss_{name}_mb"] = peak
    # What the figures depend on besides the loop: other work, and (in a virtual machine) the
    # time the host gave the vCPUs to others.
    row["load_average"] = load_average
    row["steal_pct"] = 100.0 * (steal1 - steal0) / max(total1 - total0, 1)
    return row


def bench_loop(args: argparse.Namespace) -> int:
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_loop_"))
    # The package's way (SCHED_FIFO for plant and controller, realtime.REALTIME_PRIORITY;
    # PIEZO_REALTIME=0 in the environment measures it without), then the naive way: the
    # default executor at normal priority.
    realtime = os.environ.get("PIEZO_REALTIME", "1") != "0"
    rows = []
    for executor, fifo in (("events", realtime), ("single", False)):
        for busy in (0, 1):
            print(f"loop: {executor} executor, {'SCHED_FIFO' if fifo else 'normal priority'},"
                  f" {'under load' if busy else 'idle'}, {args.duration:g} s ...", flush=True)
            rows.append(measure_loop(args.duration, executor, busy, log_dir, fifo))
    targets = {"rate_hz": ">= 999", "stale_pct": "<= 0.1 (<= 1 under load)",
               "latency_p99_ms": "<= 0.5", "period_dev_p99_ms": "<= 0.1"}
    return finish("loop", rows, args.json, targets=targets, logs=str(log_dir))


class ParameterStorm:
    """Issue 5's parameter storm on a running /controller: atomic sets of (kp, ki = R kp), kp
    cycling through STORM_FACTORS of its value (R: the current ki / kp, so every set is one
    pair of a known ratio and a torn one shows). For `piezo bench storm` and test_ros_faults."""

    def __init__(self, client: Any) -> None:
        from rcl_interfaces.srv import SetParametersAtomically

        self.client = client
        self.original = client.get_parameters("/controller", ["kp", "ki"])
        self.ratio = float(self.original["ki"]) / float(self.original["kp"])
        self.kps = [float(self.original["kp"]) * f for f in STORM_FACTORS]
        self.service = client.node.create_client(SetParametersAtomically,
                                                 "/controller/set_parameters_atomically")
        if not client.spin_until(self.service.service_is_ready, 10.0):
            raise RuntimeError("/controller/set_parameters_atomically is not available")

    def send(self, total: int, rate: float = STORM_RATE,
             answered: Callable[[float], None] | None = None) -> list[Any]:
        """``total`` sets at ``rate`` a second, spinning between them; their futures.
        ``answered`` gets each answer's round trip [s] as it comes."""
        from rcl_interfaces.msg import Parameter
        from rcl_interfaces.srv import SetParametersAtomically

        from piezo_control.ros.client import to_parameter_value

        futures: list[Any] = []
        start = time.monotonic()
        while (k := len(futures)) < total:
            due = start + k / rate
            if time.monotonic() < due:
                self.client.spin_once(min(due - time.monotonic(), 0.005))
                continue
            kp = self.kps[k % len(self.kps)]
            request = SetParametersAtomically.Request(parameters=[
                Parameter(name="kp", value=to_parameter_value(kp)),
                Parameter(name="ki", value=to_parameter_value(self.ratio * kp))])
            sent = time.monotonic()
            futures.append(self.service.call_async(request))
            if answered is not None:
                futures[-1].add_done_callback(
                    lambda _, sent=sent: answered(time.monotonic() - sent))
        return futures

    def close(self) -> None:
        """The gains put back as they were."""
        self.client.set_or_raise("/controller", self.original)
        self.client.node.destroy_client(self.service)


@contextmanager
def parameter_storm() -> Iterator[Callable[[float], dict[str, Any]]]:
    """A ParameterStorm's client, joined to the graph for the block; ``run(duration)`` sends
    STORM_RATE sets a second for ``duration`` seconds. Its figures: sets sent and answered, and
    the round trip of each answer."""
    from piezo_control.ros.client import RosClient

    client = RosClient("piezo_bench_storm")
    try:
        storm = ParameterStorm(client)

        def run(duration: float) -> dict[str, Any]:
            total, round_trips = round(duration * STORM_RATE), []
            storm.send(total, answered=round_trips.append)
            client.spin_until(lambda: len(round_trips) == total, 5.0)
            storm.close()
            rtt = np.array(round_trips) * 1e3
            return {"sets": total, "answered": len(round_trips),
                    "set_rtt_p50_ms": float(np.percentile(rtt, 50)) if rtt.size else math.nan,
                    "set_rtt_p99_ms": float(np.percentile(rtt, 99)) if rtt.size else math.nan}

        yield run
    finally:
        client.close()


def bench_storm(args: argparse.Namespace) -> int:
    """The loop (as bench_loop's idle rows) during a parameter storm of STORM_RATE atomic sets
    a second; this process only sends the sets, so the loop's figures are the storm's."""
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_storm_"))
    realtime = os.environ.get("PIEZO_REALTIME", "1") != "0"
    rows = []
    for executor, fifo in (("events", realtime), ("single", False)):
        print(f"storm: {executor} executor, {'SCHED_FIFO' if fifo else 'normal priority'},"
              f" {STORM_RATE:g} sets/s for {args.duration:g} s ...", flush=True)
        rows.append(measure_loop(args.duration, executor, 0, log_dir, fifo,
                                 activity=parameter_storm))
    return finish("storm", rows, args.json, targets={"stale_pct": "<= 0.5"}, logs=str(log_dir))


@contextmanager
def repeated_joins() -> Iterator[Callable[[float], dict[str, Any]]]:
    """Clients that join the graph one after another, each on a context (a participant) of its
    own as a tool's process would: it reads two of /controller's parameters, stays JOIN_STAY
    seconds and leaves. ``run(duration)`` keeps that up for ``duration`` seconds."""
    from piezo_control.ros.client import RosClient

    def run(duration: float) -> dict[str, Any]:
        end, joins = time.monotonic() + duration, 0
        while time.monotonic() < end - JOIN_STAY - 1.0:
            client = RosClient("piezo_bench_join", domain_id=int(os.environ["ROS_DOMAIN_ID"]))
            try:
                client.get_parameters("/controller", ["kp", "ki"])
                client.spin_for(JOIN_STAY)
            finally:
                client.close()
            joins += 1
            time.sleep(1.0)
        return {"joins": joins}

    yield run


def bench_join(args: argparse.Namespace) -> int:
    """The loop while tools join the graph again and again, with JOIN_HOGS busy processes
    loading the machine: stretches of STALL without commands at the plant (whose watchdog
    applies 0 V then), with the nodes' own transport (UDP) and with Fast DDS's default shared
    memory."""
    log_dir = Path(tempfile.mkdtemp(prefix="piezo_bench_join_"))
    realtime = os.environ.get("PIEZO_REALTIME", "1") != "0"
    rows = []
    for label, transport in (("UDP (the nodes' own)", {}),
                             ("shared memory (Fast DDS's default)",
                              {"FASTDDS_BUILTIN_TRANSPORTS": "DEFAULT"})):
        print(f"join: nodes over {label}, {JOIN_HOGS} busy processes, {args.duration:g} s ...",
              flush=True)
        with environment(**transport):
            row = measure_loop(args.duration, "events", JOIN_HOGS, log_dir, realtime,
                               activity=repeated_joins)
        rows.append({"transport": label, **row})
    return finish("join", rows, args.json, targets={"stalls_over_100ms": "0"},
                  logs=str(log_dir))


BENCHMARKS = {"loop": bench_loop, "storm": bench_storm, "join": bench_join, "plant": bench_plant,
              "offline": bench_offline, "lockstep": bench_lockstep}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="piezo bench", description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("name", choices=sorted(BENCHMARKS))
    parser.add_argument("--duration", type=float, default=None,
                        help="seconds per case: loop, join 60 (wall), storm, offline 10, lockstep"
                             " 10 (sim)")
    parser.add_argument("--periods", type=int, default=20000, help="plant: periods per preset")
    parser.add_argument("--batch", type=int, default=1000, help="offline: loops in the batch")
    parser.add_argument("--batch-duration", type=float, default=1.0,
                        help="offline: simulated seconds of each batch loop")
    parser.add_argument("--json", type=Path, default=None, help="where to write the JSON")
    args = parser.parse_args(argv)
    if args.duration is None:
        args.duration = 60.0 if args.name in ("loop", "join") else 10.0
    return BENCHMARKS[args.name](args)


if __name__ == "__main__":
    sys.exit(main())
