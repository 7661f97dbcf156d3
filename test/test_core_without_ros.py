"""Every module of the core's rooms (every room but piezo_control.ros and piezo_control.cli, and
the modules beside the rooms) imports and runs with no ROS at all.

Each check runs in a fresh interpreter whose import system refuses rclpy, the rcl and rmw
layers, rosidl, builtin_interfaces and every message, service and interface package, and
records each attempt: a core module that imports one of them, even inside a try, fails here.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "piezo_control"
# Every room but ros/ and cli/, and the modules beside the rooms: none of them may import ROS.
CORE_ROOMS = tuple(sorted(p.name for p in PACKAGE.iterdir()
                          if (p / "__init__.py").exists() and p.name not in ("ros", "cli")))
BESIDE_ROOMS = [f"piezo_control.{p.stem}" for p in sorted(PACKAGE.glob("*.py"))
                if p.stem != "__init__"]

# Runs in the child: install the refusing finder, import what it is asked to, report as JSON.
CHILD = r"""
import importlib, json, pkgutil, sys

REFUSED = {"rclpy", "rcl", "rpyutils", "builtin_interfaces", "launch", "launch_ros",
           "message_filters"}
REFUSED_PREFIXES = ("rcl_", "rclpy", "rmw", "rosidl", "launch_", "tf2")
REFUSED_SUFFIXES = ("_msgs", "_srvs", "_interfaces", "_actions")
attempts = []


def refused(name):
    top = name.split(".", 1)[0]
    return (top in REFUSED or top.startswith(REFUSED_PREFIXES)
            or top.endswith(REFUSED_SUFFIXES))


class RefuseRos:
    def find_spec(self, name, path=None, target=None):
        if refused(name):
            attempts.append(name)
            raise ModuleNotFoundError(f"{name}: ROS refused in this test", name=name)
        return None


sys.meta_path.insert(0, RefuseRos())


def raise_error(name):
    raise


def modules(package):
    root = importlib.import_module(package)
    names = [package]
    for info in pkgutil.walk_packages(root.__path__, package + ".", onerror=raise_error):
        if not info.name.endswith("__main__"):
            names.append(info.name)
    return names


request = json.loads(sys.argv[1])
imported, errors = [], {}
core = [name for room in request["rooms"] for name in modules(f"piezo_control.{room}")]
for name in [*core, *request["extra"]]:
    try:
        importlib.import_module(name)
        imported.append(name)
    except Exception as error:
        errors[name] = f"{type(error).__name__}: {error}"

result = {"imported": imported, "errors": errors, "attempts": attempts}
if request["simulate"] and not errors:
    from piezo_control.analysis.simulation import Scenario, simulate
    from piezo_control.references.waveforms import Waveform
    from piezo_control.plant.presets import PX300

    run = simulate(Scenario(PX300, {"mode": "pi", "kp": 12501.0, "ki": 4.167e6},
                            Waveform("sine", 10e-6, 0.0, 1.0), duration=1.0))
    late = run.time >= 0.25
    error, reference = run.reference[late] - run.displacement[late], run.reference[late]
    result["samples"] = len(run.time)
    result["rms_error"] = float((error ** 2).mean() ** 0.5)
    result["rms_reference"] = float((reference ** 2).mean() ** 0.5)
result["attempts"] = attempts
result["loaded"] = sorted(m for m in sys.modules if refused(m))
print(json.dumps(result))
"""


def modules_in(folder: str) -> set[str]:
    """The dotted names of every module and package under ``folder``, from the files."""
    names = set()
    for path in (ROOT / folder).rglob("*.py"):
        parts = path.relative_to(ROOT).with_suffix("").parts
        names.add(".".join(parts[:-1] if parts[-1] == "__init__" else parts))
    return names


def run_child(extra: list[str], simulate: bool) -> dict:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(
        p for p in (str(ROOT), os.environ.get("PYTHONPATH", "")) if p))
    request = json.dumps({"extra": extra, "simulate": simulate, "rooms": CORE_ROOMS})
    done = subprocess.run([sys.executable, "-c", CHILD, request],
                          capture_output=True, text=True, env=env, cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_every_module_of_the_core_rooms_imports_and_simulates_without_ros():
    result = run_child(BESIDE_ROOMS, simulate=True)
    assert not result["errors"], result["errors"]
    assert not result["attempts"], f"a ROS-free module tried to import {result['attempts']}"
    assert not result["loaded"]
    assert {"control", "plant", "safety"} <= set(CORE_ROOMS)
    assert set(result["imported"]) >= set(BESIDE_ROOMS).union(
        *(modules_in(f"piezo_control/{room}") for room in CORE_ROOMS))
    assert result["samples"] == 1000
    # a loop that tracks: the error is a small part of the 10 um sine (0 V would leave all of it)
    assert result["rms_reference"] > 6e-6
    assert 0.0 < result["rms_error"] < 0.2 * result["rms_reference"]


def test_the_refusal_catches_a_ros_import():
    result = run_child(["rclpy", "sensor_msgs.msg", "piezo_control.ros.messages"],
                       simulate=False)
    assert set(result["errors"]) == {"rclpy", "sensor_msgs.msg", "piezo_control.ros.messages"}
    assert "rclpy" in result["attempts"] and "sensor_msgs" in result["attempts"]
    assert not result["loaded"]
