"""Lockstep through the real nodes: the offline core's runs exactly, run after run in one session,
and the same bag twice: in one session, and with the plant, controller and reference generator
each in a process of its own instead of composed in one (lockstep_loop)."""

from __future__ import annotations

import subprocess
from collections import defaultdict
from dataclasses import replace

import numpy as np
import pytest

from piezo_control.analysis.metrics import tracking_metrics
from piezo_control.analysis.run_report import late_share
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.reader import read_bag
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform
from piezo_control.ros.processes import node_command
from piezo_control.ros.session import LockstepSession

# The demo's adaptive gains (config/px300_demo.yaml), a square with a load step inside the run.
NOISY = PX300.with_sensor_noise(0.002)  # [V]: the seed matters, and each run must reset it
SCENARIO = Scenario(
    NOISY,
    dict(mode="adaptive", voltage_min=-7.5, voltage_max=7.5, regressor="desired",
         ke_initial=10.431, theta0_initial=8.149, theta1_initial=651958.0, theta2_initial=16.299,
         k1=300.0, k2=100.0, beta_0=1e4, beta_3=1e5, sgn_width=1e-3, velocity_cutoff=100.0),
    Waveform("square", 25e-6, 25e-6, 2.0), 1.2, load_steps=[(0.7, 3.0)])
# Between two runs of SCENARIO in one session: other mode, gains, waveform, seed and no load.
OTHER = Scenario(NOISY, dict(mode="pi", voltage_min=-7.5, voltage_max=7.5, kp=12501.0,
                             ki=4.167e6), Waveform("sine", 20e-6, 5e-6, 3.0), 0.8, seed=7)


def contents(bag) -> dict[str, list[bytes]]:
    """Every message's CDR bytes per topic, in order; the receive (log) times left out."""
    topics: dict[str, list[bytes]] = defaultdict(list)
    for topic, _, _, data in read_bag(bag):
        topics[topic].append(data)
    return dict(topics)


@pytest.fixture(scope="module")
def session_runs(ros_env, tmp_path_factory):
    """SCENARIO, OTHER and SCENARIO again through one composed session, then SCENARIO through
    the three nodes in separate processes."""
    out = tmp_path_factory.mktemp("lockstep")
    order = [SCENARIO, OTHER, SCENARIO]
    with LockstepSession(SCENARIO, out / "logs") as session:
        runs = [(session.run(scene, out / f"bag{i}"), out / f"bag{i}")
                for i, scene in enumerate(order)]
        with pytest.raises(ValueError, match="voltage_max"):
            session.run(replace(OTHER, controller={**OTHER.controller, "voltage_max": 5.0}),
                        out / "refused")
        warmups = [session.warmup_episodes]
    separate = out / "separate"
    with LockstepSession(SCENARIO, out / "separate_logs", composed=False) as session:
        runs.append((session.run(SCENARIO, separate), separate))
        warmups.append(session.warmup_episodes)
    print(f"\nwarm-up episodes: {warmups} (composed, separate)")
    return runs


@pytest.mark.parametrize("index", [0, 1])
def test_lockstep_equals_the_offline_core(session_runs, index):
    run, _ = session_runs[index]
    scenario = (SCENARIO, OTHER)[index]
    offline = simulate(scenario)
    assert run.time.size == offline.time.size == scenario.samples
    for name in ("reference", "displacement", "command"):
        assert np.allclose(getattr(run, name), getattr(offline, name), rtol=1e-9, atol=0.0), name
    assert np.array_equal(run.load_force, offline.load_force)
    # the plant's effort: it held each command over the step after its sample, none late
    assert np.array_equal(run.held[:-1], run.command[:-1]) and np.isnan(run.held[-1])
    assert late_share(run, 0.0) == 0.0
    ours, theirs = (tracking_metrics(r.time, r.reference, r.displacement, r.command, 0.2,
                                     voltage_limits=(-7.5, 7.5)).as_dict()
                    for r in (run, offline))
    for key, value in theirs.items():
        assert ours[key] == pytest.approx(value, rel=1e-9, abs=1e-15, nan_ok=True), key


@pytest.mark.parametrize("again", [2, 3], ids=["same session", "separate processes"])
def test_two_lockstep_runs_record_identical_messages(session_runs, again):
    a, b = contents(session_runs[0][1]), contents(session_runs[again][1])
    assert set(a) == {"/displacement", "/reference", "/voltage_command", "/controller_state"}
    assert {topic: len(m) for topic, m in a.items()} == {topic: len(m) for topic, m in b.items()}
    assert a == b


def test_composed_nodes_refuse_the_wall_clock(ros_env):
    """lockstep_loop with the defaults (plant in real time): an error naming the nodes, exit 2,
    instead of three loops sharing one thread."""
    result = subprocess.run(node_command("lockstep_loop"), capture_output=True, text=True,
                            timeout=120, stdin=subprocess.DEVNULL)
    assert result.returncode == 2, result.stderr
    assert "plant, controller, reference_generator would run on the wall clock" in result.stderr
