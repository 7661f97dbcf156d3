"""`piezo`: its help is generated from the verb modules and lists every verb; each verb's help
works; `piezo bench` lists its benchmarks and each has a help of its own options; the help
needs neither ROS nor the numeric stack."""

from __future__ import annotations

import pkgutil
import re
import subprocess
import sys
from pathlib import Path

import pytest

import piezo_control.cli
from piezo_control.cli import bench
from piezo_control.cli import main as cli

ROOT = Path(__file__).resolve().parent.parent
# The command line's verbs, none of which may go: one module each, listed by `piezo --help`.
REQUIRED_VERBS = {"run", "param", "record", "bag", "analyze", "reproduce", "identify", "bench",
               "demo"}
# the entry point and what the verbs share
NOT_VERBS = {"main", "verb", "__main__", "controller_state"}

# A child that refuses ROS and the packages a pip install may lack, then runs `piezo ARGS`
# (a help) and prints which of the heavy packages were imported.
REFUSING = """
import sys

REFUSED = ("rclpy", "rcl_interfaces", "builtin_interfaces", "sensor_msgs", "std_msgs",
           "std_srvs", "diagnostic_msgs", "rosgraph_msgs", "matplotlib", "scipy")

class Refuse:
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in REFUSED or name.startswith("rosidl"):
            raise ImportError(f"{name} refused")
        return None

sys.meta_path.insert(0, Refuse())
from piezo_control.cli.main import main
try:
    main(sys.argv[1:])
except SystemExit as done:
    code = done.code
heavy = sorted({m.split(".")[0] for m in sys.modules} & {"numpy", "numba", "yaml", *REFUSED})
print("HEAVY", heavy, "CODE", code)
"""


def test_every_verb_module_is_registered_and_the_required_verbs_are_there():
    modules = {m.name for m in pkgutil.iter_modules(piezo_control.cli.__path__)} - NOT_VERBS
    assert set(cli.VERBS) == modules
    assert REQUIRED_VERBS <= modules
    for name in cli.VERBS:
        module = cli.verb_module(name)
        assert callable(module.add_arguments) and callable(module.main)
        assert module.DESCRIPTION and "\n" not in module.DESCRIPTION


def test_help_lists_every_verb_with_its_description_without_ros_or_numpy():
    done = subprocess.run([sys.executable, "-c", REFUSING, "--help"], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    out = done.stdout
    for name in cli.VERBS:
        line = next((line for line in out.splitlines() if line.split()[:1] == [name]), None)
        assert line is not None, f"{name} missing from piezo --help"
        assert cli.verb_module(name).DESCRIPTION in line
    assert out.rstrip().endswith("HEAVY [] CODE 0"), out[-300:]


@pytest.mark.parametrize("name", cli.VERBS)
def test_each_verb_help_exits_0(name, capsys):
    with pytest.raises(SystemExit) as done:
        cli.main([name, "--help"])
    assert done.value.code == 0
    assert capsys.readouterr().out.startswith(f"usage: piezo {name}")


def test_an_unknown_verb_is_refused_with_the_verbs(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["frobnicate"])
    assert done.value.code == 2
    error = capsys.readouterr().err
    assert "invalid choice: 'frobnicate'" in error and all(name in error for name in cli.VERBS)


# Each benchmark's options (--json besides): its help shows these and no other benchmark's.
BENCHMARK_OPTIONS = {
    "host": {"--duration"}, "loop": {"--duration", "--case"},
    "storm": {"--duration", "--case"}, "join": {"--duration", "--case"},
    "plant": {"--periods"}, "offline": {"--duration", "--batch", "--batch-duration"},
    "lockstep": {"--duration", "--case"}, "control": {"--duration", "--stage", "--layer"},
    "tracking": {"--duration", "--nodes"}, "scan": {"--lines", "--frames", "--image", "--nodes"},
    "restart": {"--restarts"}, "soak": {"--minutes"}, "tune": {"--duration", "--stage"},
}


def test_bench_help_lists_every_benchmark_with_its_description(capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["bench", "--help"])
    assert done.value.code == 0
    lines = capsys.readouterr().out.splitlines()
    assert set(bench.BENCHMARKS) == set(BENCHMARK_OPTIONS)
    for name, benchmark in bench.BENCHMARKS.items():
        assert benchmark.description and "\n" not in benchmark.description
        line = next((line for line in lines if line.split()[:1] == [name]), None)
        assert line is not None, f"{name} missing from piezo bench --help"
        assert line.split(None, 1)[1] == benchmark.description


@pytest.mark.parametrize("name", BENCHMARK_OPTIONS)
def test_each_benchmark_help_shows_its_own_options_only(name, capsys):
    with pytest.raises(SystemExit) as done:
        cli.main(["bench", name, "--help"])
    assert done.value.code == 0
    out = capsys.readouterr().out
    assert out.startswith(f"usage: piezo bench {name} ")
    shown = set(re.findall(r"--[a-z][a-z-]*", out))
    assert shown == {"--help", "--json", *BENCHMARK_OPTIONS[name]}


@pytest.mark.parametrize("argv", [["bench", "--help"], ["bench", "loop", "--help"]])
def test_bench_help_needs_neither_ros_nor_numpy(argv):
    done = subprocess.run([sys.executable, "-c", REFUSING, *argv], capture_output=True,
                          text=True, cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    assert "usage: piezo bench" in done.stdout
    assert done.stdout.rstrip().endswith("HEAVY [] CODE 0"), done.stdout[-300:]


def test_the_console_script_and_python_m_give_the_same_help():
    script = Path(sys.executable).with_name("piezo")
    if not script.is_file():
        pytest.skip("the piezo console script is not installed beside this interpreter")
    by_module = subprocess.run([sys.executable, "-m", "piezo_control.cli", "--help"],
                               capture_output=True, text=True, cwd=ROOT, timeout=60)
    by_script = subprocess.run([str(script), "--help"], capture_output=True, text=True,
                               cwd=ROOT, timeout=60)
    assert by_module.returncode == by_script.returncode == 0
    assert by_module.stdout == by_script.stdout
    assert all(name in by_module.stdout for name in cli.VERBS)


def test_param_type_names_follow_rcl_interfaces():
    from rcl_interfaces import msg

    from piezo_control.cli.param import TYPE_NAMES

    numbers = {"not set": "NOT_SET", "boolean": "BOOL", "integer": "INTEGER",
               "double": "DOUBLE", "string": "STRING", "byte array": "BYTE_ARRAY",
               "boolean array": "BOOL_ARRAY", "integer array": "INTEGER_ARRAY",
               "double array": "DOUBLE_ARRAY", "string array": "STRING_ARRAY"}
    assert [TYPE_NAMES[getattr(msg.ParameterType, f"PARAMETER_{numbers[name]}")]
            for name in TYPE_NAMES] == list(TYPE_NAMES)


def test_reproduce_runs_a_lane_a_cpu_by_default_and_says_so(monkeypatch, capsys):
    from piezo_control.cli import reproduce
    from piezo_control.cli.verb import parse

    monkeypatch.setattr("os.sched_getaffinity", lambda pid: {0, 3, 5})
    assert parse(reproduce.__name__, ["--out", "repro"]).lanes == 3
    assert parse(reproduce.__name__, ["--out", "repro", "--lanes", "1"]).lanes == 1
    with pytest.raises(SystemExit):
        cli.main(["reproduce", "--help"])
    assert "one a CPU this process may use, 3 here" in " ".join(capsys.readouterr().out.split())
