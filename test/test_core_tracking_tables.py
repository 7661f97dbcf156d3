"""docs/control.md's offline tracking tables, reproduced: every figure of "Offline, every layer
on px300" and "Offline, the best controller on every stage", and the claims of the paragraphs
beside them, from `piezo bench control`'s own table (piezo_control.experiments.beyond, its runs
batched a share a core). The compiled core gives the same figures on any machine, so each figure
must print as the docs print it: docs and code cannot drift apart.

One module-scoped table (every layer on every stage of the bench, four periodic references
learned over 12 s: 560 runs) serves every test here."""

from __future__ import annotations

from pathlib import Path

import pytest

from piezo_control.experiments.beyond import LAYERS, PI_NOTCH, REFERENCES, TARGETS, table

CONTROL_DOC = Path(__file__).resolve().parents[1] / "docs" / "control.md"
BEST = "adaptive + feedforward + learning"
COLUMNS = [f"{reference} [nm]" for reference in REFERENCES]


@pytest.fixture(scope="module")
def figures() -> dict[tuple[str, str], list[float]]:
    """(stage, layer) -> RMS error [nm] on each reference of REFERENCES, for the whole table
    `piezo bench control` prints (140 rows), computed once for the module."""
    return {(row["stage"], row["controller"]): [row[column] for column in COLUMNS]
            for row in table()}


def doc_table(heading: str) -> list[list[str]]:
    """The cells of the first markdown table under ``heading`` of docs/control.md, its header
    row first, the |---| row left out, bold marks removed."""
    lines = CONTROL_DOC.read_text().splitlines()
    start = lines.index(heading)
    rows: list[list[str]] = []
    for line in lines[start + 1:]:
        if line.startswith("|"):
            if not line.startswith("|---"):
                rows.append([cell.strip().strip("*") for cell in line.strip("|").split("|")])
        elif rows:
            break
    return rows


def printed(nm: float) -> str:
    """A figure as the docs print it: to 0.1 nm below 100 nm, to 1 nm above."""
    return f"{nm:g}" if nm < 100.0 else f"{round(nm)}"


def ratios(figures, stage: str, layer: str) -> list[float]:
    """The stage's figures over px300's, reference by reference."""
    return [a / b for a, b in zip(figures[stage, layer], figures["px300", layer])]


def test_every_layer_on_px300_prints_as_the_docs_table(figures):
    header, targets, *rows = doc_table("### Offline, every layer on px300")
    assert header[1:] == list(REFERENCES)
    assert targets[1:] == [f"<= {t * 1e9:.0f}" for t in TARGETS]
    assert [row[0] for row in rows] == [*LAYERS, PI_NOTCH,
                                        "adaptive, k2 100, velocity_cutoff 100 Hz"]
    for layer, *cells in rows:
        assert [printed(nm) for nm in figures["px300", layer]] == cells, layer


def test_the_best_layer_meets_every_target_with_the_docs_margins(figures):
    """'Every target is met, the square with 3.5x margin, the triangle with 6x'."""
    margins = [target * 1e9 / nm for target, nm in zip(TARGETS, figures["px300", BEST])]
    assert min(margins) > 1.0
    assert round(margins[2], 1) == 3.5 and round(margins[3]) == 6


def test_the_best_controller_on_every_stage_prints_as_the_docs_table(figures):
    header, *rows = doc_table("### Offline, the best controller on every stage")
    assert len(header) == 1 + len(REFERENCES)
    stages = [stage for stage, layer in figures if layer == BEST]
    assert [row[0] for row in rows] == stages  # px300, each model, each perturbation
    for stage, *cells in rows:
        assert [printed(nm) for nm in figures[stage, BEST]] == cells, stage
        # 'every row within 2x of px300, none unstable'
        assert max(ratios(figures, stage, BEST)) < 2.0, stage


def test_every_layer_on_every_stage_as_the_docs_say(figures):
    """The paragraph under the stage table, of the 140 rows `piezo bench control` prints."""
    stages = [stage for stage, layer in figures if layer == BEST]
    # adaptive + learning within 2x but on both sines with gain -20 % (112, 48.7 nm)
    for stage in stages:
        over = [i for i, r in enumerate(ratios(figures, stage, "adaptive + learning")) if r > 2]
        assert over == ([0, 1] if stage == "px300 gain-20" else []), stage
    assert [printed(nm) for nm in figures["px300 gain-20", "adaptive + learning"][:2]] == [
        "112", "48.7"]
    # learning off, the friction feedforward fitted on px300 is up to 51x its px300 figure on
    # the gain and stiffness +/-20 % stages, each at least 5x on its worst reference
    off = [max(ratios(figures, f"px300 {q}{sign}20", "adaptive + feedforward"))
           for q in ("gain", "stiffness") for sign in "+-"]
    assert min(off) > 5.0 and round(max(off)) == 51
    # the demo's PI (its feedforward and learning) does not track the Bouc-Wen stages: 40-100
    # um, it oscillates
    for stage in ("px300_bouc_wen", "px300_bouc_wen_creep"):
        assert all(40e3 < nm < 100e3 for nm in figures[stage, "pi + feedforward + learning"])
    # and is 8-19x worse on the Prandtl-Ishlinskii ones, on the +/-50 um sine and the triangle,
    # better than on px300 on the small sine and the square
    on_pi = [ratios(figures, stage, "pi + feedforward + learning")
             for stage in ("px300_pi", "px300_pi_creep")]
    worse = [ratio[i] for ratio in on_pi for i in (0, 3)]
    assert round(min(worse)) == 8 and round(max(worse)) == 19
    assert max(ratio[i] for ratio in on_pi for i in (1, 2)) < 1.0
    # PI behind the notch is within 1.25x everywhere
    assert max(max(ratios(figures, stage, PI_NOTCH)) for stage in stages) < 1.255
