"""analyze.figure's reduction of a plotted signal to the pixel resolution, and its PNGs."""

import numpy as np
import pytest
from PIL import Image

from piezo_control.analysis.run_report import (
    COLUMN_WIDTH,
    FIGURE_DPI,
    FIGURE_HEIGHT,
    Analysed,
    analyse,
    envelope,
    figure,
)
from piezo_control.analysis.simulation import Run


def test_envelope_keeps_each_buckets_extremes_in_sample_order():
    rng = np.random.default_rng(3)
    x = np.arange(10_007) * 1e-3
    y = np.cumsum(rng.normal(size=x.size))
    kept_x, kept_y = envelope(x, y, 100)
    assert kept_x.size <= 3 * 100 + 100  # first, min and max per bucket, plus the short tail
    assert np.all(np.diff(kept_x) > 0)  # a subsequence: in order, no sample twice
    assert np.array_equal(kept_y, y[np.searchsorted(x, kept_x)])
    per_bucket = y.size // 100
    for start in range(0, per_bucket * 100, per_bucket):
        block = slice(start, start + per_bucket)
        inside = kept_y[(kept_x >= x[block][0]) & (kept_x <= x[block][-1])]
        assert inside.min() == y[block].min() and inside.max() == y[block].max()
    assert (kept_x[0], kept_x[-1]) == (x[0], x[-1])


def test_envelope_leaves_a_signal_of_few_samples_per_bucket_alone():
    x, y = np.arange(300.0), np.sin(np.arange(300.0))
    kept_x, kept_y = envelope(x, y, 100)
    assert kept_x is x and kept_y is y


def synthetic(reference: bool) -> Run:
    time = np.arange(20_000) * 1e-3
    target = 5e-6 * np.sign(np.sin(2 * np.pi * time))
    return Run(time=time, reference=target if reference else np.full(time.size, np.nan),
               displacement=0.9 * target, command=target * 1e5,
               load_force=np.zeros(time.size))


@pytest.mark.parametrize("closed, opened", [(1, 0), (2, 0), (0, 1), (2, 1)])
def test_figure_draws_every_column(closed, opened, tmp_path):
    rows = [analyse(f"closed {k}", synthetic(True), 1.0) for k in range(closed)] + [
        Analysed(f"open {k}", synthetic(False), None) for k in range(opened)]
    png = figure(rows, tmp_path / "figure.png", "title")
    with Image.open(png) as image:  # a column of COLUMN_WIDTH inches per run
        assert image.size == (round(COLUMN_WIDTH * FIGURE_DPI * (closed + opened)),
                              round(FIGURE_HEIGHT * FIGURE_DPI))
