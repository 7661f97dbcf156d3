"""Every file `piezo identify` writes from the identification program's record is one the
controller takes: ControllerConfig builds it and a controller node started with --params-file
holds its values, on px300, the other hysteresis models and a stage whose fits fail (their
values left out, each said in one line and in the file); px300's file tracks in closed loop."""

from __future__ import annotations

import contextlib
import io
import json
import re

import pytest
import yaml
from ros_helpers import STARTUP_TIMEOUT, demo_params

from piezo_control.analysis.identify import (
    HysteresisFit,
    Identification,
    LuGreFit,
    write_parameter_file,
)
from piezo_control.analysis.metrics import rms
from piezo_control.analysis.simulation import Scenario, open_loop_run, simulate
from piezo_control.bags.runs import write_run
from piezo_control.cli import identify
from piezo_control.control.config import CONTROLLER_PARAMS, ControllerConfig
from piezo_control.plant.presets import PX300, get_preset
from piezo_control.references.excitation import program_commands
from piezo_control.references.waveforms import Waveform

# Each fit's parameters, as the controller names them: a fit left out leaves out all of them.
GROUPS = {
    "eq. (10)": {"ke_initial", "theta0_initial", "theta1_initial", "theta2_initial",
                 "theta3_initial"},
    "hysteresis": {"feedforward_radius", "feedforward_bias",
                   *(f"feedforward_weight_{i}" for i in range(8))},
    "lugre": {"feedforward_bristle_stiffness", "feedforward_bristle_damping",
              "feedforward_coulomb", "feedforward_stiction", "feedforward_stribeck_velocity"},
    "notch": {"notch_frequency", "notch_quality"},
    "feedforward": {"feedforward"},
}
# (preset, perturbation): px300, the other two hysteresis models, and Bouc-Wen with twice its
# hysteresis, whose LuGre fit wants a Stribeck velocity of ~3 km/s (feedforward_stribeck_velocity
# takes at most 10 m/s) and whose eq. (10) free run diverges.
STAGES = {"px300": ("px300", ""), "bouc_wen": ("px300_bouc_wen", ""), "pi": ("px300_pi", ""),
          "failing": ("px300_bouc_wen", "hysteresis+100")}
LEFT_OUT = re.compile(r"piezo identify: left out (.+?): (.+)")


@pytest.fixture(scope="module")
def identified(tmp_path_factory) -> dict[str, dict]:
    """Each stage's file, what `piezo identify` said (stderr) and printed (the fits' JSON)."""
    out = {}
    for name, (preset, perturbation) in STAGES.items():
        folder = tmp_path_factory.mktemp(name)
        record = open_loop_run(get_preset(preset, perturbation), program_commands(1e-3))
        bag = write_run(record, folder / "identification")
        path, said, printed = folder / "identified.yaml", io.StringIO(), io.StringIO()
        with contextlib.redirect_stderr(said), contextlib.redirect_stdout(printed):
            assert identify.main([str(bag), "--resonance", "--output", str(path)]) == 0
        text = printed.getvalue()
        out[name] = {"path": path, "said": said.getvalue(), "text": path.read_text(),
                     "fits": json.loads(text[:text.index("\n}\n") + 2]),
                     "values": yaml.safe_load(path.read_text())["/**/controller"][
                         "ros__parameters"]}
    return out


@pytest.mark.parametrize("stage", STAGES)
def test_each_file_builds_a_controller_and_says_what_it_left_out(identified, stage):
    got = identified[stage]
    values = got["values"]
    ControllerConfig.of(values)  # ValueError if the controller refused any of it
    said = dict(LEFT_OUT.findall(got["said"]))
    in_file = dict(re.findall(r"# Left out: (.+?): (.+)", got["text"]))
    assert said == in_file  # one line each, the same in the file
    kept = [g for g in GROUPS if g not in said]
    if "hysteresis" not in kept and "lugre" not in kept:
        kept.remove("feedforward")  # no feedforward fitted: none to choose
    assert set(values) == set().union(*(GROUPS[g] for g in kept))
    assert all(isinstance(values[name], CONTROLLER_PARAMS[name].kind) for name in values)


def test_px300_keeps_every_fit_and_names_lugre_best_where_pi_cannot_take_it(identified):
    got = identified["px300"]
    said = dict(LEFT_OUT.findall(got["said"]))
    assert set(said) == {"feedforward"}
    assert "lugre explains the record best" in said["feedforward"]
    assert "needs mode adaptive" in said["feedforward"]
    volts = PX300.model.force_per_volt * PX300.chain.amplifier.gain
    assert got["values"]["feedforward_coulomb"] == pytest.approx(
        PX300.model.coulomb_force / volts, rel=0.03)


def test_the_other_hysteresis_models_get_the_feedforward_that_fits_them(identified):
    pi = identified["pi"]
    assert pi["values"]["feedforward"] == "hysteresis"  # the better of the two held out
    assert "piezo identify: feedforward hysteresis explains the record best" in pi["said"]
    left_out = dict(LEFT_OUT.findall(pi["said"]))
    assert set(left_out) == {"eq. (10)", "lugre"}  # docs/identification.md's table
    assert "free run" in left_out["eq. (10)"]
    assert "feedforward_stribeck_velocity must be <= 10" in left_out["lugre"]
    assert set(dict(LEFT_OUT.findall(identified["bouc_wen"]["said"]))) == {"feedforward"}


def test_a_value_out_of_its_range_and_a_poor_fit_are_left_out(identified):
    got = identified["failing"]
    said = dict(LEFT_OUT.findall(got["said"]))
    assert got["fits"]["lugre"]["stribeck_velocity"] > CONTROLLER_PARAMS[
        "feedforward_stribeck_velocity"].high  # the fit wants it; the file has none of it
    assert "feedforward_stribeck_velocity must be <= 10" in said["lugre"]
    assert "command residual" in said["hysteresis"] and "diverges" in said["eq. (10)"]
    assert not GROUPS["lugre"] & set(got["values"])


def test_the_reported_stribeck_velocity_and_a_notch_past_nyquist_are_left_out(tmp_path):
    """The LuGre fit of a stage of another hysteresis model, as reported: vs 241 m/s at a
    command residual of 121 mV (3.2 % of the command's RMS), refused at launch; left out now,
    by its residual, and by vs's range alone at px300's 1.3 mV; the rest written."""
    dynamics = Identification(ke=11.7, theta0=0.8, theta1=7.5e5, theta2=190.0, theta3=0.3,
                              fit_rms=0.0, simulation_rms=0.0, samples=0)
    hysteresis = HysteresisFit(4.3e-6, 0.0, (1e5,) + (0.0,) * 7, 0.014, command_rms=3.8)
    path = tmp_path / "identified.yaml"
    for residual, why in ((0.121, "command residual fitted (121 mV)"),
                          (0.0013, "feedforward_stribeck_velocity must be <= 10")):
        lugre = LuGreFit(46875.0, 0.0, 0.78, 0.94, 241.03, residual, command_rms=3.8)
        written = write_parameter_file(dynamics, path, hysteresis=hysteresis, lugre=lugre,
                                       notch={"notch_frequency": 600.0, "notch_quality": 1.0})
        assert why in written.left_out["lugre"]
        assert "Nyquist" in written.left_out["notch"]
        assert set(written.left_out) == {"lugre", "notch"}
        values = yaml.safe_load(path.read_text())["/**/controller"]["ros__parameters"]
        assert not (GROUPS["lugre"] | GROUPS["notch"]) & set(values)
        assert ControllerConfig.of(values).feedforward.feedforward.value == "hysteresis"
        assert path.read_text().count("# Left out: ") == 2


def test_px300s_file_tracks_in_closed_loop_over_the_demos_controller(identified):
    """config/px300_demo.yaml's controller (the adaptive law with the LuGre feedforward), the
    learning off, with px300's file over it (its estimates, friction and notch), offline on
    px300: a 1 Hz sine of +/-50 um within 0.3 um RMS over its second period. Measured: 140 nm;
    the demo's own values 28 nm, with only the file's feedforward 27 nm, with only its
    estimates 95 nm (the demo's are px300's true k/m, KE), with its notch off 92 nm."""
    values = {**demo_params()["controller"], "learning": "none", **identified["px300"]["values"]}
    run = simulate(Scenario(PX300, values, Waveform("sine", 50e-6, 0.0, 1.0), 2.0))
    last = run.time >= 1.0
    assert rms(run.reference[last] - run.displacement[last]) < 0.3e-6


@pytest.mark.slow
def test_a_controller_node_takes_each_file_by_params_file(identified, ros_env, ros_client,
                                                          tmp_path):
    from rcl_interfaces.srv import GetParameters

    from piezo_control.ros.client import from_parameter_value
    from piezo_control.ros.processes import running

    nodes = [("controller", ["--params-file", str(identified[stage]["path"]),
                             "-r", f"__ns:=/{stage}"]) for stage in STAGES]
    with running(nodes, ros_env, tmp_path) as processes:
        services = [f"/{stage}/controller/get_parameters" for stage in STAGES]
        assert ros_client.spin_until(lambda: all(
            ros_client.service_ready(GetParameters, s) for s in services), STARTUP_TIMEOUT), [
            (p.poll(), log.read_text()) for p, log in zip(processes, sorted(tmp_path.iterdir()))]
        ros_client.spin_for(2.0)  # the reply paths too (a reply before them is lost)
        for stage in STAGES:
            values = identified[stage]["values"]
            defaults = {name: CONTROLLER_PARAMS[name].default
                        for name in set().union(*GROUPS.values()) - set(values)}
            names = [*values, *defaults]
            # four nodes starting on two loaded CPUs: the first answer may take a while
            response = ros_client.call(GetParameters, f"/{stage}/controller/get_parameters",
                                       GetParameters.Request(names=names), STARTUP_TIMEOUT, 1)
            got = dict(zip(names, map(from_parameter_value, response.values)))
            assert got == {**values, **defaults}, stage
        assert all(p.poll() is None for p in processes)

