"""The identification program (core.excitation), the excitation node's runtime, and `piezo
identify` taking a record of it apart at its rests: each model from the section made for it."""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

from piezo_control.analysis.identify import fit_record, record_sections
from piezo_control.analysis.simulation import open_loop_run
from piezo_control.bags.runs import read_run, write_run
from piezo_control.bags.writer import BagWriter
from piezo_control.cli import identify
from piezo_control.plant.presets import PX300
from piezo_control.references.excitation import (
    DEFAULT_AMPLITUDE,
    IDENTIFICATION,
    REST,
    ExcitationRuntime,
    program_commands,
    program_duration,
)
from piezo_control.safety.diagnostics import OK, WARN

DT = 1e-3
COMMANDS = program_commands(DT)
LUGRE = PX300.model
VOLTS = LUGRE.force_per_volt * PX300.chain.amplifier.gain  # [N] per command volt
RADIUS = 4.3e-6  # [m], feedforward_radius's default


@pytest.fixture(scope="module")
def record():
    return open_loop_run(PX300, COMMANDS, DT)


def test_the_program_is_its_sections_each_followed_by_a_rest_at_0_v():
    assert COMMANDS.size == round(program_duration() / DT) == 23500
    assert np.abs(COMMANDS).max() == pytest.approx(DEFAULT_AMPLITUDE, rel=1e-6)
    assert np.abs(program_commands(DT, 3.5)).max() == pytest.approx(3.5, rel=1e-6)
    end = 0
    for section in IDENTIFICATION:
        end += round(section.duration / DT)
        assert not COMMANDS[end:end + round(REST / DT)].any(), section.name
        end += round(REST / DT)


def test_the_sections_are_found_again_slow_fast_fast(record):
    found = record_sections(record.time, record.command)
    assert [(s.start, s.slow) for s in found] == [(0, True), (6499, False), (13000, False)]
    assert [s.stop for s in found] == [6000, 12500, 23000]
    # Late commands through the nodes: the plant held the one before for a sample now and then.
    late = COMMANDS.copy()
    for k in range(100, COMMANDS.size, 37):
        late[k] = late[k - 1]
    assert [s.slow for s in record_sections(record.time, late)] == [True, False, False]
    # The plant stalled 50 ms every 150: each time its stage stepped once while the program
    # went on, a jump of the command (what two real-time records beside tests showed).
    stalled = COMMANDS[np.arange(COMMANDS.size) % 150 < 100]
    assert [s.slow for s in record_sections(record.time[:stalled.size], stalled)] == [
        True, False, False]
    # A record without rests is one section, fitted whole.
    assert len(record_sections(record.time[:6000], COMMANDS[:6000])) == 1


def test_each_model_is_fitted_to_its_section_and_recovers_px300(record):
    fitted = fit_record(record.time, record.displacement, record.command, RADIUS)
    assert fitted.refused == {}
    lugre = fitted.lugre
    assert lugre.bristle_stiffness == pytest.approx(LUGRE.sigma0 / VOLTS, rel=0.03)
    assert lugre.coulomb == pytest.approx(LUGRE.coulomb_force / VOLTS, rel=0.03)
    assert lugre.stiction == pytest.approx(LUGRE.stiction_force / VOLTS, rel=0.05)
    assert lugre.stribeck_velocity == pytest.approx(LUGRE.stribeck_velocity, rel=0.1)
    # eq. (10): KE / theta1 is the static gain, theta1 between k/m and (k + sigma0)/m
    dynamics = fitted.dynamics
    static_gain = VOLTS / LUGRE.stiffness
    assert dynamics.ke / dynamics.theta1 == pytest.approx(static_gain, rel=0.05)
    assert LUGRE.stiffness / LUGRE.mass < dynamics.theta1 < (
        (LUGRE.stiffness + LUGRE.sigma0) / LUGRE.mass)


def test_identify_writes_every_model_of_the_programs_record(record, tmp_path, capsys):
    bag = write_run(record, tmp_path / "identification")
    out = tmp_path / "identified.yaml"
    assert identify.main([str(bag), "--resonance", "--output", str(out)]) == 0
    printed = capsys.readouterr().out
    sections = yaml.safe_load(printed[:printed.index("\n}\n") + 2])["sections_s"]
    assert sections == {"dynamics": [6.499, 12.499], "resonance": [13.0, 22.999],
                        "feedforward": [0.0, 5.999]}
    params = yaml.safe_load(out.read_text())["/**/controller"]["ros__parameters"]
    assert params["feedforward_coulomb"] == pytest.approx(LUGRE.coulomb_force / VOLTS, rel=0.03)
    # the small-signal mode, where the stiffness is k + sigma0 (piezo_control.plant.presets)
    mode = math.sqrt((LUGRE.stiffness + LUGRE.sigma0) / LUGRE.mass) / (2 * math.pi)
    assert params["notch_frequency"] == pytest.approx(mode, rel=0.01)


def test_an_open_loop_bag_pairs_each_sample_with_the_command_held_after_it(tmp_path):
    """The plant's effort says which command it held; without it, the command logged before
    the next sample (a recorder logs each command after its sample)."""
    run = open_loop_run(PX300, COMMANDS[:50], DT)
    with_effort = read_run(write_run(run, tmp_path / "effort"))
    assert np.array_equal(with_effort.command[:-1], run.command[:-1])
    assert math.isnan(with_effort.command[-1])  # held after the last sample: not known
    plain = tmp_path / "logged"
    with BagWriter(plain) as bag:
        from rosbags.typesys import Stores, get_typestore

        store = get_typestore(Stores.ROS2_JAZZY)
        types = store.types
        bag.add_topic("/displacement", "sensor_msgs/msg/JointState")
        bag.add_topic("/voltage_command", "std_msgs/msg/Float64")
        for k, (x, u) in enumerate(zip(run.displacement, run.command)):
            stamp = types["builtin_interfaces/msg/Time"](sec=0, nanosec=k * 1_000_000)
            sample = types["sensor_msgs/msg/JointState"](
                header=types["std_msgs/msg/Header"](stamp=stamp, frame_id="stage"),
                name=["stage"], position=np.array([x]), velocity=np.zeros(0),
                effort=np.zeros(0))
            ns = 10**9 + k * 1_000_000
            bag.write("/displacement", bytes(store.serialize_cdr(
                sample, "sensor_msgs/msg/JointState")), ns + 50_000)
            bag.write("/voltage_command", bytes(store.serialize_cdr(
                types["std_msgs/msg/Float64"](data=float(u)), "std_msgs/msg/Float64")),
                ns + 400_000)  # the answer, 0.35 ms after its sample
    logged = read_run(plain)
    assert np.array_equal(logged.command, run.command)


def test_the_runtime_holds_0_v_until_ready_then_places_samples_by_their_stamps():
    runtime = ExcitationRuntime(DT, DEFAULT_AMPLITUDE, "stage")
    assert runtime.report().level == WARN  # not started
    assert runtime.on_displacement(5_000_000, ["stage"], ready=False) == 0.0
    assert runtime.first_ns is None
    start = 7_000_000
    assert runtime.on_displacement(start, ["stage"], ready=True) == COMMANDS[0]
    assert runtime.on_displacement(start + 1_000_000, ["stage"], True) == COMMANDS[1]
    # a lost sample shifts nothing: sample 3 gets command 3
    assert runtime.on_displacement(start + 3_000_000, ["stage"], True) == COMMANDS[3]
    assert runtime.on_displacement(start + 2_000_000, ["stage"], True) == COMMANDS[3]  # late
    assert runtime.on_displacement(start + 4_000_000, ["other"], True) is None
    assert runtime.counts == {"answered": 5, "late": 1, "malformed": 0, "other_joint": 1}
    assert runtime.report().level == WARN  # a sample dropped
    assert not runtime.done
    last = start + (COMMANDS.size - 1) * 1_000_000
    assert runtime.on_displacement(last, ["stage"], True) == 0.0
    assert runtime.done


def test_a_clean_run_reports_ok():
    runtime = ExcitationRuntime(DT, DEFAULT_AMPLITUDE, "stage")
    for k in range(10):
        runtime.on_displacement(k * 1_000_000, ["stage"], True)
    report = runtime.report()
    assert report.level == OK and "0.010 of 23.5 s" in report.message


def test_a_late_command_is_counted_where_the_plant_held_the_one_before():
    """`piezo analyze`'s late commands: the steps whose held command (the plant's effort) is
    not the one the controller sent for the sample before."""
    from dataclasses import replace

    from piezo_control.analysis.run_report import late_share

    run = open_loop_run(PX300, COMMANDS[:1000], DT)
    assert late_share(run, 0.0) != late_share(run, 0.0)  # NaN: no held commands known
    held = run.command.copy()
    held[500:510] = held[499]  # a 10 ms stall: the plant held sample 499's command
    assert late_share(replace(run, held=held), 0.0) == pytest.approx(10 / 1000)
    assert late_share(replace(run, held=held), 0.6) == 0.0


def test_late_commands_leave_the_friction_fit_as_in_lockstep():
    """The friction section as three processes in real time record it: now and then the plant
    held the command before for 1-4 samples, then the program had jumped on to the sample's
    own (4.7 % of the steps held). Each late command kicks the stage's mode: z driven by a
    filtered velocity lost the ringing's path (fc came out 0.25 V on this record), the ringing
    itself is no slow motion. Fitted on the steady samples with z on the measured moves: px300's
    friction within 3 %, as in lockstep."""
    program = COMMANDS[:6500]  # the sines and their rest
    held, rng, k = program.copy(), np.random.default_rng(0), 50
    while k < 6000:
        late = int(rng.integers(1, 5))
        held[k:k + late] = held[k - 1]
        k += late + int(rng.integers(20, 80))
    run = open_loop_run(PX300, held, DT)  # what the plant's efforts say it held, and did
    fitted = fit_record(run.time, run.displacement, run.command, RADIUS)
    assert np.mean(np.diff(held[:6000]) == 0.0) == pytest.approx(0.047, abs=0.001)
    assert 0.5 < fitted.steady_share < 0.9  # the ring-down after each kink left out
    assert fitted.lugre.coulomb == pytest.approx(LUGRE.coulomb_force / VOLTS, rel=0.03)
    assert fitted.lugre.stiction == pytest.approx(LUGRE.stiction_force / VOLTS, rel=0.05)
    assert fitted.lugre.bristle_stiffness == pytest.approx(LUGRE.sigma0 / VOLTS, rel=0.03)
