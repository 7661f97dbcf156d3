"""Short runs of every `piezo bench` command: they run, print their table and write JSON.
The figures themselves are not asserted (docs/performance.md has them, from full runs)."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest

from piezo_control.cli import main as cli
from piezo_control.cli.bench import host
from piezo_control.cli.bench.loop import loop_statistics


def run(capsys, tmp_path, *argv: str) -> dict:
    out = tmp_path / "bench.json"
    assert cli.main(["bench", *argv, "--json", str(out)]) == 0
    assert "piezo bench" in capsys.readouterr().out
    data = json.loads(out.read_text())
    assert data["machine"]["nproc"] >= 1 and data["rows"]
    return data


def test_bench_plant_and_offline_run_and_print_their_tables(capsys, tmp_path):
    plant = run(capsys, tmp_path, "plant", "--periods", "200")
    assert {row["preset"] for row in plant["rows"]} == {"paper", "px300"}
    offline = run(capsys, tmp_path, "offline", "--duration", "0.2", "--batch", "20",
                  "--batch-duration", "0.1")
    assert all(row["samples_per_s"] > 0 for row in offline["rows"])


def test_bench_host_runs_and_prints_its_table(ros_env, capfd, tmp_path, monkeypatch):
    # capfd: the EventsExecutor's faulthandler needs stderr's file descriptor
    monkeypatch.setattr(host, "WAKE_UPS", 50)
    rows = {row["case"]: row for row in run(capfd, tmp_path, "host", "--duration", "0.4")["rows"]}
    slack = rows["sleep 1 ms, timer slack 1 ns"]
    assert 0.0 <= slack["late_p50_us"] <= slack["late_p99_us"] <= slack["late_max_us"]
    assert rows["1 kHz loop on deadlines, 0.4 s"]["longest_ms"] >= 1.0
    assert "EventsExecutor.spin_once 1 ms, nothing to do" in rows
    # measured where the kernel takes the request, else the node's reason instead
    polling = rows["sleep 1 ms, timer slack 1 ns, idle CPUs polling"]
    assert ("late_p50_us" in polling) != ("note" in polling)
    if "late_p50_us" in polling:
        assert 0.0 <= polling["late_p50_us"] <= polling["late_p99_us"] <= polling["late_max_us"]


def test_host_stalls_count_the_long_periods():
    ticks = np.arange(6001) * 1e-3  # 6 s at 1 kHz ...
    ticks[3000:] += 4e-3  # ... with one 5 ms period
    figures = host.stalls(ticks, 6.0)
    assert figures["stalls_per_min"] == pytest.approx(10.0)
    assert figures["longest_ms"] == pytest.approx(5.0)
    assert figures["period_dev_p99_ms"] == pytest.approx(0.0, abs=1e-9)


def test_loop_statistics_pairs_commands_with_their_samples():
    # samples every 1 ms; the controller's first command answers sample 2, 0.3 ms after it;
    # the command of sample 500 comes 1.2 ms late: sample 501 steps without it (stale), and the
    # late command is charged to sample 501, 0.2 ms after it (the freshest possible pairing)
    ticks = np.arange(1000) * 1e-3
    arrivals = ticks[2:] + 3e-4
    arrivals[498] = ticks[500] + 1.2e-3
    stats = loop_statistics(ticks, arrivals, 0.0, 1.0)
    assert stats["rate_hz"] == pytest.approx(1000.0)
    assert stats["latency_p50_ms"] == pytest.approx(0.3)
    assert stats["latency_max_ms"] == pytest.approx(0.3)
    assert stats["stale_pct"] == pytest.approx(100.0 * 3 / 999)  # samples 1, 2 and 501
    # a controller that answers every other sample only
    skipping = loop_statistics(ticks, ticks[::2] + 3e-4, 0.0, 1.0)
    assert skipping["latency_max_ms"] == pytest.approx(0.3)
    assert skipping["stale_pct"] == pytest.approx(100.0 * 499 / 999)
    # the late command: 1.9 ms after the one before it
    assert (stats["longest_command_gap_ms"], stats["stalls_over_100ms"]) == (pytest.approx(1.9), 0)
    # the controller silent for the 150 samples from 100 on: 151 ms between two commands, over
    # the plant's watchdog's 100 ms
    silent = loop_statistics(ticks, np.delete(arrivals, np.s_[98:248]), 0.0, 1.0)
    assert silent["longest_command_gap_ms"] == pytest.approx(151.0)
    assert silent["stalls_over_100ms"] == 1


# One case of each kind, chosen by --case (the suite's time): each starts its own processes.
LOOP_CASES = {
    "loop": ("three processes, normal priority, outside", "composed, normal priority, outside",
             "on one CPU"),
    "storm": ("on one CPU",), "join": ("UDP",),
    "lockstep": ("one session", "nothing recorded"),
}


@pytest.mark.slow
@pytest.mark.load_tolerant  # a smoke run: it asserts the tables' rows, not their figures
def test_bench_loop_storm_join_and_lockstep_run_and_print_their_tables(ros_env, tmp_path):
    # In child processes: rclpy needs real file descriptors, which pytest's capture replaces.
    rows = {}
    for name, duration in (("loop", "1"), ("storm", "0.5"), ("join", "5"), ("lockstep", "0.5")):
        out = tmp_path / f"{name}.json"
        cases = [argument for case in LOOP_CASES[name] for argument in ("--case", case)]
        done = subprocess.run([sys.executable, "-m", "piezo_control.cli", "bench", name,
                               "--duration", duration, *cases, "--json", str(out)],
                              env=ros_env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, done.stdout + done.stderr
        assert f"piezo bench {name}" in done.stdout
        rows[name] = json.loads(out.read_text())["rows"]
    # an outside subscriber and a recorder beside three processes, beside `loop`, and beside
    # three processes with plant and controller on one CPU
    assert [(r["nodes"], r["loop_cpu"]) for r in rows["loop"]] == [
        ("three processes", "any"), ("composed (loop)", "any"), ("three processes", "auto")]
    assert all(r["rate_hz"] > 0 and r["recorder"] and r["outside_rate_hz"] > 0
               for r in rows["loop"])
    # 0.5 s of 200 sets a second, answered and put back; the loop measured before, while the
    # storm client joins and during
    assert [(row["sets"], row["loop_cpu"]) for row in rows["storm"]] == [(100, "auto")]
    assert all(0 < row["answered"] <= row["sets"] and 0 <= row["before_stale_pct"] <= 100
               and 0 <= row["join_stale_pct"] <= 100
               for row in rows["storm"])
    # one client joins in 5 s, over the nodes' own transport
    assert [(row["transport"], row["joins"]) for row in rows["join"]] == [
        ("UDP (the nodes' own)", 1)]
    # a stall counted where, and only where, two commands came over 100 ms apart
    assert all((row["stalls_over_100ms"] > 0) == (row["longest_command_gap_ms"] > 100.0)
               for row in rows["join"])
    # composed and three processes with a recorder, and composed alone: none times out
    assert [row["timeouts"] for row in rows["lockstep"]] == [0] * 3
    assert all(row["overhead_per_run_s"] > 0 for row in rows["lockstep"])
    # each row also as a share of the offline core's speed of the same run
    assert all(0 < row["share_of_core_pct"] < 100 for row in rows["lockstep"])


def test_bench_case_that_matches_nothing_names_the_cases():
    done = subprocess.run([sys.executable, "-m", "piezo_control.cli", "bench", "storm",
                           "--case", "no such case"], capture_output=True, text=True,
                          stdin=subprocess.DEVNULL, env={**os.environ, "PIEZO_REALTIME": "0"})
    assert done.returncode == 1 and done.stdout == ""
    assert done.stderr.strip().splitlines() == [
        "piezo bench: no case matches --case no such case; the cases: events executor,"
        " normal priority; single executor, normal priority; events executor, normal priority,"
        " outside subscriber and recorder; events executor, normal priority, plant and"
        " controller on one CPU (PIEZO_LOOP_CPU=auto); controller main thread per set, normal"
        " priority"]


@pytest.mark.slow
def test_bench_tracking_composed_runs_and_prints_its_table(ros_env, tmp_path):
    # 0.5 s of learning a case and as much measured (the asserts need rows, not their
    # figures): the table's rows, each beside its offline figure.
    out = tmp_path / "tracking.json"
    done = subprocess.run([sys.executable, "-m", "piezo_control.cli", "bench", "tracking",
                           "--duration", "0.5", "--nodes", "composed", "--json", str(out)],
                          env=ros_env, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stdout + done.stderr
    rows = json.loads(out.read_text())["rows"]
    learned = [r for r in rows if r["controller"] == "adaptive + feedforward + learning"]
    assert len(learned) == 5 and all(r["nodes"] == "composed" for r in rows)
    assert all(r["received_%"] > 50.0 and r["rms_nm"] > 0.0 for r in learned)
    assert all(r["offline_nm"] > 0.0 for r in learned[:4])
    # the plant's own counts, from its diagnostics: a forecast step is a stale one
    counted = [r for r in rows if "stale_steps" in r]
    assert counted and all(0 <= r["forecast_steps"] <= r["stale_steps"] for r in counted)
    bandwidths = [r for r in rows if "bandwidth_hz" in r]
    assert [r["controller"] for r in bandwidths] == [
        "pi", "pi, gains x3 behind a notch", "adaptive + feedforward"]


def test_bench_tune_takes_stages_by_seed_and_the_fast_triangle_on_its_lines():
    """`piezo bench tune`'s stages (px300, or a seed the plant draws by stage_seed) and its
    measure: the 25 Hz triangle's error only where the reference is within the central 80 % of
    its span, every other reference's all of it. (The live run itself is `piezo tune --live`'s,
    test_tune_live.py, then the loop's.)"""
    from piezo_control.cli.bench.tune import line_error, stages
    from piezo_control.plant.random_stages import draw_stage
    from piezo_control.tuning.prediction import FAST_TRIANGLE, STANDARD

    (px300, _, none), (drawn, stage, args) = stages(["px300", "1003"])
    assert (px300, none, drawn, args) == ("px300", [], "random1003", ["-p", "stage_seed:=1003"])
    assert stage == draw_stage(1003)
    with pytest.raises(SystemExit, match="px300 nor a seed"):
        stages(["px301"])
    amplitude = STANDARD[FAST_TRIANGLE].amplitude
    reference = np.array([0.0, 0.79, 0.81, -0.79, -0.81, 1.0]) * amplitude
    error = np.arange(6.0)
    record = {"reference": reference, "error": error}
    assert line_error(FAST_TRIANGLE, record).tolist() == [0.0, 1.0, 3.0]
    assert line_error(next(iter(STANDARD)), record).tolist() == error.tolist()
