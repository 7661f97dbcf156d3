"""Bags of offline runs, `piezo analyze`, `piezo identify` and `piezo reproduce --offline`."""

import json
import time

import numpy as np
import pytest
import yaml
from ros_helpers import FIG9_RMS_SHARE

from piezo_control.analysis.identify import Identification
from piezo_control.analysis.metrics import tracking_metrics
from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.runs import read_run, write_run
from piezo_control.cli import analyze, identify
from piezo_control.control.controller import Controller
from piezo_control.experiments.report import write_report
from piezo_control.experiments.reproduction import (
    Case,
    identification_run,
    record_offline,
    reproduce,
    run_offline,
    scenario,
    summary,
)
from piezo_control.plant.presets import PX300
from piezo_control.references.waveforms import Waveform

PI = {"mode": "pi", "kp": 12501.0, "ki": 4.167e6, "voltage_min": -7.5, "voltage_max": 7.5}


@pytest.fixture(scope="module")
def pi_run():
    return simulate(Scenario(PX300, PI, Waveform("square", 25e-6, 25e-6, 1.0), 2.0))


def test_a_run_survives_the_bag_round_trip(pi_run, tmp_path):
    bag = write_run(pi_run, tmp_path / "pi")
    back = read_run(bag)
    for name in ("time", "reference", "displacement", "command"):
        np.testing.assert_allclose(getattr(back, name), getattr(pi_run, name), rtol=0,
                                   atol=1e-12)
    assert set(back.state) == set(pi_run.state)


def test_analyze_writes_the_metrics_of_the_run(pi_run, tmp_path):
    bag = write_run(pi_run, tmp_path / "pi")
    out = tmp_path / "analysis"
    assert analyze.main([str(bag), "--out", str(out), "--skip", "1.0",
                         "--voltage-limits", "-7.5", "7.5"]) == 0
    expected = tracking_metrics(pi_run.time, pi_run.reference, pi_run.displacement,
                                pi_run.command, 1.0, None, (-7.5, 7.5)).as_dict()
    got = json.loads((out / "metrics.json").read_text())["pi"]
    assert got.pop("late_command_share") == 0.0  # offline, every command in time
    assert got == pytest.approx(expected, nan_ok=True)
    assert got["edges"] == 2  # in [1 s, 2 s): the fall at 1 s and the rise at 1.5 s
    assert (out / "figure.png").stat().st_size > 10_000
    assert "| pi |" in (out / "metrics.md").read_text()


def test_identify_recovers_the_static_gain_and_seeds_the_controller(tmp_path):
    bag = write_run(identification_run(), tmp_path / "excitation")
    out = tmp_path / "identified.yaml"
    assert identify.main([str(bag), "--output", str(out)]) == 0
    params = yaml.safe_load(out.read_text())["/**/controller"]["ros__parameters"]
    lugre = PX300.model
    # quasi-static: KE / theta1 = displacement per command volt = K_E * 10 / k
    static_gain = lugre.force_per_volt * PX300.chain.amplifier.gain / lugre.stiffness
    assert params["ke_initial"] / params["theta1_initial"] == pytest.approx(static_gain, rel=0.05)
    # the mass: theta1 between k/m and (k + sigma0)/m (presliding stiffens the stage)
    assert lugre.stiffness / lugre.mass < params["theta1_initial"] < (
        (lugre.stiffness + lugre.sigma0) / lugre.mass)
    # the file builds the adaptive controller, its estimates seeded with the fitted values
    controller = Controller({**params, "mode": "adaptive"})
    estimates = controller.carried_state.laws.adaptive.estimates
    assert tuple(estimates) == tuple(params[f"{name}_initial"] for name in (
        "ke", "theta0", "theta1", "theta2", "theta3"))


def test_reproduce_offline_writes_summary_report_and_bags(tmp_path):
    outcomes = reproduce(tmp_path, record_offline, ("tuned",), figures=("9",))
    assert len(outcomes) == 8  # 2 amplitudes x 2 frequencies x (adaptive, PI twin)
    entries = summary(outcomes, tmp_path)
    write_report(outcomes, tmp_path, mode="offline", started=time.monotonic())
    keys = {"figure", "controller", "waveform", "amplitude", "offset", "frequency",
            "load_force", "bag", "metrics"}
    for entry in entries:
        assert keys <= set(entry)
        assert (tmp_path / entry["bag"] / "metadata.yaml").is_file()
        assert entry["metrics"]["rms_error"] < (
            FIG9_RMS_SHARE[entry["controller"]] * entry["amplitude"])
    pi = {(e["amplitude"], e["frequency"]): e for e in entries if e["controller"] == "pi"}
    for e in entries:
        if e["controller"] == "adaptive":  # the paper's claim, on every sine
            twin = pi[(e["amplitude"], e["frequency"])]
            assert e["metrics"]["rms_error"] * 2 < twin["metrics"]["rms_error"]
    report = (tmp_path / "report.md").read_text()
    assert "PI against adaptive" in report and "figures/" in report


IDENTIFIED = Identification(ke=11.7, theta0=0.8, theta1=7.5e5, theta2=190.0, theta3=0.3,
                            fit_rms=0.0, simulation_rms=0.0, samples=0)
NODE_CASES = [Case("9", mode, "tuned", "px300", Waveform("sine", amplitude, 0.0, 2.0), periods=2)
              for mode, amplitude in (("adaptive", 50e-6), ("pi", 20e-6), ("adaptive", 10e-6))]


@pytest.fixture(scope="module")
def through_the_nodes(ros_env, tmp_path_factory):
    """NODE_CASES through `piezo reproduce`'s node runner, two lockstep lanes side by side (ROS
    domains d and d + 1), and the first case offline too: one set of sessions serves both tests
    below. (jobs, the bags as they finished, the runner, the first case's offline bag)."""
    from piezo_control.ros.reproduction import NodeRunner

    out = tmp_path_factory.mktemp("reproduce_nodes")
    jobs = [(case, scenario(case, IDENTIFIED), out / f"bag{i}")
            for i, case in enumerate(NODE_CASES)]
    run_offline(jobs[0][0], jobs[0][1], out / "offline")
    runner = NodeRunner(lockstep=True, log_dir=out / "logs", lanes=2)
    try:
        finished = list(runner.record(jobs))
    finally:
        runner.close()
    return jobs, finished, runner, out / "offline"


def test_reproduce_through_the_nodes_gives_the_offline_metrics(through_the_nodes):
    """A Fig. 9 case through `piezo reproduce`'s node runner (lockstep) and offline."""
    jobs, finished, runner, offline_bag = through_the_nodes
    assert jobs[0] in finished and runner.repeated == []  # nothing was run again
    case, _, bag = jobs[0]
    offline, nodes = read_run(offline_bag), read_run(bag)
    skip = 1.0 / case.waveform.frequency
    expected = tracking_metrics(offline.time, offline.reference, offline.displacement,
                                offline.command, skip).as_dict()
    got = tracking_metrics(nodes.time, nodes.reference, nodes.displacement, nodes.command,
                           skip).as_dict()
    assert got == pytest.approx(expected, rel=1e-9, nan_ok=True)


def test_two_lanes_run_their_cases_apart_and_exactly(through_the_nodes):
    """Two lockstep lanes side by side (ROS domains d and d + 1): each bag is its own case's."""
    jobs, finished, runner, _ = through_the_nodes
    assert sorted(bag.name for _, _, bag in finished) == ["bag0", "bag1", "bag2"]
    assert len(runner.sessions) == 2 and runner.repeated == []
    for case, scene, bag in jobs:
        nodes, offline = read_run(bag), simulate(scene)
        for name in ("reference", "displacement", "command"):
            assert np.allclose(getattr(nodes, name), getattr(offline, name), rtol=1e-9,
                               atol=0.0), (case.name, name)
