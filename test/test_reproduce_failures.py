"""A reproduction is never lost to one broken case: the node runner runs a broken case once more
in a new session, and a case that fails again is reported as failed in summary.json and
report.md beside every other case. The sessions here are stand-ins that simulate the case in the
core (the nodes' runs equal it): what is tested is the runner's and the report's handling."""

from __future__ import annotations

import json
import time
from collections import Counter
from pathlib import Path

import pytest
from ros_helpers import FIG9_RMS_SHARE

from piezo_control.analysis.simulation import Scenario, simulate
from piezo_control.bags.runs import write_run
from piezo_control.experiments.report import write_report
from piezo_control.experiments.reproduction import reproduce, summary
from piezo_control.ros import reproduction as node_reproduction

ALWAYS_BROKEN = "fig9_pi_tuned_sine_m10to10um_1Hz"
BROKEN_ONCE = "fig9_adaptive_tuned_sine_m50to50um_1Hz"
BROKEN = "lockstep run broken: per-sample messages missing from the bag: {'/displacement': 358}"


class StandInSession:
    """LockstepSession's part the runner uses; its runs of ALWAYS_BROKEN always break, the
    first run of BROKEN_ONCE breaks."""

    started: list[StandInSession] = []
    attempts: Counter[str] = Counter()

    def __init__(self, first: Scenario, log_dir: Path, domain_id: int) -> None:
        self.closed = False

    def start(self) -> StandInSession:
        StandInSession.started.append(self)
        return self

    def accepts(self, scenario: Scenario) -> bool:
        return True

    def record(self, scenario: Scenario, bag: Path) -> None:
        assert not self.closed
        StandInSession.attempts[bag.name] += 1
        if bag.name == ALWAYS_BROKEN or (bag.name == BROKEN_ONCE
                                         and StandInSession.attempts[bag.name] == 1):
            bag.mkdir(parents=True)  # a part-written bag, which the runner removes
            raise RuntimeError(BROKEN)
        write_run(simulate(scenario), bag)

    def close(self) -> None:
        self.closed = True


def test_a_case_broken_twice_is_reported_failed_and_the_rest_is_kept(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(node_reproduction, "LockstepSession", StandInSession)
    runner = node_reproduction.NodeRunner(lockstep=True, log_dir=tmp_path / "logs", lanes=1)
    outcomes = reproduce(tmp_path, runner.record, ("tuned",), figures=("9",))
    runner.close()
    entries = {Path(e["bag"]).name: e for e in summary(outcomes, tmp_path)}
    write_report(outcomes, tmp_path, mode=runner.describe(), started=time.monotonic())
    (tmp_path / "summary.json").write_text(json.dumps(list(entries.values())))

    assert len(entries) == 8  # every case of Fig. 9, the failed one too
    assert StandInSession.attempts[ALWAYS_BROKEN] == 2  # run once more, not more
    assert StandInSession.attempts[BROKEN_ONCE] == 2
    failed = entries.pop(ALWAYS_BROKEN)
    assert failed["failed"] == BROKEN and failed["metrics"] == {}
    assert not (tmp_path / failed["bag"]).exists()
    for name, entry in entries.items():  # the broken-once case included, from its second run
        assert "failed" not in entry, name
        assert entry["metrics"]["rms_error"] < (
            FIG9_RMS_SHARE[entry["controller"]] * entry["amplitude"]), name
    # each failure ended its session: the retry and the cases after it ran in new ones
    assert len(StandInSession.started) == 3
    report = (tmp_path / "report.md").read_text()
    assert f"## Cases that failed (not in the tables below)\n\n- `{ALWAYS_BROKEN}`: {BROKEN}" \
        in report
    assert "fig9_adaptive_tuned_sine_m10to10um_1Hz" in report  # its twin's row is still there
    assert "3 broken run(s)" in runner.describe()  # two of ALWAYS_BROKEN, one of BROKEN_ONCE
