"""What a user meets when something is missing: a command whose Python package is not installed
stops before any work, with exit code 2 and one line saying what to install."""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent

# Runs `piezo ARGS` in a child where the packages in BLOCKED cannot be imported.
BLOCKING = """
import sys

BLOCKED = set(sys.argv[1].split(","))

class Block:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {name!r}")
        return None

sys.meta_path.insert(0, Block())
from piezo_control.cli.main import main
sys.exit(main(sys.argv[2:]))
"""


def piezo(*args: str, blocked: tuple[str, ...] = ()) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-c", BLOCKING, ",".join(blocked) or "-", *args],
                          cwd=ROOT, capture_output=True, text=True, timeout=120)


def one_error_line(done: subprocess.CompletedProcess[str]) -> str:
    """The one line a failed command wrote, after checking that it is the only output."""
    assert done.returncode == 2, (done.returncode, done.stdout, done.stderr)
    assert done.stdout == ""
    lines = done.stderr.splitlines()
    assert len(lines) == 1, done.stderr
    assert "Traceback" not in done.stderr
    return lines[0]


def test_analyze_without_matplotlib_stops_at_once_saying_what_to_install(tmp_path: Path) -> None:
    out = tmp_path / "analysis"
    started = time.monotonic()
    done = piezo("analyze", str(tmp_path / "bag"), "--out", str(out), blocked=("matplotlib",))
    line = one_error_line(done)
    assert "piezo analyze" in line and "matplotlib" in line and "pip install matplotlib" in line
    assert not out.exists()  # nothing done
    assert time.monotonic() - started < 30


def test_reproduce_without_scipy_or_rosbags_names_both_before_any_work(tmp_path: Path) -> None:
    out = tmp_path / "reproduction"
    line = one_error_line(piezo("reproduce", "--offline", "--out", str(out),
                                blocked=("scipy", "rosbags")))
    assert "piezo reproduce" in line and "pip install scipy" in line
    assert "pip install rosbags" in line and "python3-rosbags-pip" in line
    assert not out.exists()


def test_reproduce_on_the_nodes_needs_ros_offline_does_not(tmp_path: Path) -> None:
    line = one_error_line(piezo("reproduce", "--out", str(tmp_path / "r"), blocked=("rclpy",)))
    assert "rclpy" in line and "requirements-ros.txt" in line and "--offline" in line


def test_identify_without_scipy_and_bag_repair_without_mcap(tmp_path: Path) -> None:
    assert "scipy" in one_error_line(piezo("identify", str(tmp_path), blocked=("scipy",)))
    line = one_error_line(piezo("bag", "repair", str(tmp_path), blocked=("mcap",)))
    assert "piezo bag" in line and "pip install mcap" in line
