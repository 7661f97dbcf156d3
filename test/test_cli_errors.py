"""What a user meets when something is missing or wrong: a command whose Python package is not
installed, or given a missing or malformed file or a directory it cannot make, stops before any
work with exit code 2 and one line naming what is wrong, never a traceback. (A killed recorder's
bag is still read up to the cut and completed by `piezo bag repair`: test_core_bag.)"""

from __future__ import annotations

import subprocess
import sys
import time
from pathlib import Path

import pytest

from piezo_control.params.files import check_params_file, params_files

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


def test_recorder_executable_without_mcap_stops_at_once(tmp_path: Path) -> None:
    # `ros2 run piezo_control recorder` and `piezo run recorder` both import the node module
    line = one_error_line(piezo("run", "recorder", blocked=("mcap",)))
    assert "the recorder" in line and "pip install mcap" in line


def test_identify_without_scipy_and_bag_repair_without_mcap(tmp_path: Path) -> None:
    assert "scipy" in one_error_line(piezo("identify", str(tmp_path), blocked=("scipy",)))
    line = one_error_line(piezo("bag", "repair", str(tmp_path), blocked=("mcap",)))
    assert "piezo bag" in line and "pip install mcap" in line


PARAMS_FILES = {  # content -> what the one line says
    "controller:\n  ros__parameters:\n    kp: [1.0\n": "not valid YAML at line 4",
    "controller:\n  kp: 1.0\n": "controller/kp is a value outside any node's ros__parameters",
    "- 1\n- 2\n": "a mapping of node names to ros__parameters expected, not a list",
    "/**:\n  ros__parameters: 3\n": "/**/ros__parameters is not a mapping",
}


@pytest.mark.parametrize("content", PARAMS_FILES)
def test_a_malformed_params_file_is_named_with_what_is_wrong(tmp_path: Path, content: str) -> None:
    path = tmp_path / "params.yaml"
    path.write_text(content)
    with pytest.raises(ValueError, match="params file") as raised:
        check_params_file(str(path))
    assert str(raised.value).startswith(f"params file {path}: {PARAMS_FILES[content]}")


def test_well_formed_and_empty_params_files_pass_as_rcl_takes_them(tmp_path: Path) -> None:
    (tmp_path / "empty.yaml").write_text("")
    check_params_file(str(tmp_path / "empty.yaml"))
    check_params_file(str(ROOT / "config" / "px300_demo.yaml"))
    assert params_files(["controller", "--ros-args", "-p", "kp:=1.0", "--params-file", "a.yaml",
                         "--", "--params-file", "not-ros.yaml", "--ros-args",
                         "--params-file", "b.yaml"]) == ["a.yaml", "b.yaml"]


@pytest.mark.parametrize("case", ["missing", "malformed"])
def test_a_node_given_a_bad_params_file_exits_2_before_rcl(tmp_path: Path, case: str) -> None:
    path = tmp_path / "params.yaml"
    if case == "malformed":
        path.write_text("controller:\n  kp: 1.0\n")
    line = one_error_line(piezo("run", "controller", "--ros-args", "--params-file", str(path)))
    assert line.startswith(f"error: params file {path}: ")
    assert ("No such file" in line) == (case == "missing")


def test_analyze_names_a_missing_or_empty_bag_directory(tmp_path: Path) -> None:
    missing, empty, out = tmp_path / "nothing", tmp_path / "empty", tmp_path / "a"
    line = one_error_line(piezo("analyze", str(missing), "--out", str(out)))
    assert line == f"error: {missing}: no such bag (a bag directory or .mcap/.db3 file)"
    empty.mkdir()
    line = one_error_line(piezo("analyze", str(empty), "--out", str(out)))
    assert line == f"error: {empty}: not a bag: it has no metadata.yaml"
    assert not out.exists()
    assert "no such bag" in one_error_line(piezo("identify", str(missing)))


def test_reproduce_into_a_directory_that_cannot_be_made(tmp_path: Path) -> None:
    (tmp_path / "file").write_text("")
    out = tmp_path / "file" / "reproduction"
    line = one_error_line(piezo("reproduce", "--offline", "--out", str(out)))
    assert line == f"error: {out}: cannot make this directory: Not a directory"


def test_an_unknown_benchmark_is_one_line_naming_the_benchmarks() -> None:
    line = one_error_line(piezo("bench", "frobnicate", "--duration", "1"))
    assert line == ("error: piezo bench: no benchmark 'frobnicate'; the benchmarks: host, loop,"
                    " storm, join, restart, soak, plant, offline, lockstep, control, tracking,"
                    " tune, scan")
