"""The figures of docs/tuning.md: each stage's identification record made offline, tuned from it
alone, then run on the true stage; the hand-tuned demo beside it on px300.

    python -m piezo_control.tuning.figures [px300|design|held-out|fresh]...   # all by default
"""

from __future__ import annotations

import statistics
import sys
import time

from piezo_control.plant.presets import PX300, PX300_BOUC_WEN, PX300_PI, Preset
from piezo_control.plant.random_stages import (
    DESIGN_SEEDS,
    FRESH_SEEDS,
    HELD_OUT_SEEDS,
    draw_stage,
)
from piezo_control.tuning.blas import one_blas_thread
from piezo_control.tuning.design import design
from piezo_control.tuning.model import identify_stage, offline_record
from piezo_control.tuning.prediction import STANDARD, targets, tracking

SETS = {"px300": (PX300, PX300_BOUC_WEN, PX300_PI),
        "design": DESIGN_SEEDS, "held-out": HELD_OUT_SEEDS, "fresh": FRESH_SEEDS}


def tuned_row(stage: Preset, seed: int = 0) -> tuple[dict[str, float], dict[str, float], float]:
    """(errors on the true stage [m], targets [m], seconds of fitting and design)."""
    record = offline_record(stage, seed=seed)
    start = time.monotonic()
    with one_blas_thread():
        found = design(identify_stage(record))
    seconds = time.monotonic() - start
    noise = stage.chain.sensor.noise_std / stage.chain.sensor.gain
    return tracking(stage, found.parameters), targets(noise), seconds


def markdown(rows: list[tuple[str, dict[str, float], dict[str, float], float]]) -> list[str]:
    """A row a stage: its errors [nm], a star where over the target, and the tune's time."""
    head = ["| stage | " + " | ".join(STANDARD) + " | tune [s] |", "|---" * (len(STANDARD) + 2)
            + "|"]
    lines = []
    for name, errors, goal, seconds in rows:
        cells = [f"{errors[r] * 1e9:.0f}" + ("*" if errors[r] > goal[r] else "")
                 for r in STANDARD]
        lines.append(f"| {name} | " + " | ".join(cells) + f" | {seconds:.1f} |")
    return head + lines


def main(argv: list[str] | None = None) -> int:
    for chosen in argv or list(SETS):
        rows = []
        for item in SETS[chosen]:
            stage = item if isinstance(item, Preset) else draw_stage(item)
            errors, goal, seconds = tuned_row(stage, item if isinstance(item, int) else 0)
            rows.append((stage.name, errors, goal, seconds))
        print(f"\n{chosen}:\n" + "\n".join(markdown(rows)))
        for name, pick in (("median", statistics.median), ("worst", max)):
            print(f"{name} [nm]: " + ", ".join(
                f"{pick(errors[r] for _, errors, _, _ in rows) * 1e9:.0f}" for r in STANDARD))
        ratios = {r: [errors[r] / goal[r] for _, errors, goal, _ in rows] for r in STANDARD}
        print("worst / median over target: " + ", ".join(
            f"{max(v):.2f} / {statistics.median(v):.2f}" for v in ratios.values()), flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
