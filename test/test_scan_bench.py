"""A short `piezo bench scan`: it runs, prints its table, writes JSON and draws the frame."""

from __future__ import annotations

import json

from piezo_control.cli import main as cli


def test_bench_scan_prints_its_rows_and_draws_the_10_hz_frame(capsys, tmp_path):
    out, image = tmp_path / "bench.json", tmp_path / "frame.png"
    assert cli.main(["bench", "scan", "--lines", "4", "--frames", "2", "--image", str(image),
                     "--json", str(out)]) == 0
    assert "piezo bench scan" in capsys.readouterr().out
    rows = json.loads(out.read_text())["rows"]
    assert [row["scan"] for row in rows] == [
        "raster 10 Hz, 4 lines", "raster 10 Hz, 4 lines", "raster 25 Hz, 4 lines",
        "raster 25 Hz, 4 lines", "spiral 25 Hz, 25 turns", "lissajous 25 Hz, 25 x periods"]
    assert all(row["x_rms_nm"] > 0.0 and row["coupling_nm"] >= 0.0 for row in rows[:4])
    assert image.read_bytes()[:4] == b"\x89PNG"
