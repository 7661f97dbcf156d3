"""The controller stands without the simulated plant: a hardware deployment installs the control
room and what it needs, never the simulator, matplotlib or scipy.

Each check imports in a fresh interpreter and lists what it loaded beyond numba itself (numba
loads parts of scipy where scipy is installed; that is numba's, not the controller's).
"""

from __future__ import annotations

import ast
import json
import subprocess
import sys
from pathlib import Path

from test_architecture import imported_modules  # relative imports resolved

ROOT = Path(__file__).resolve().parent.parent

# What the controller must not load: the simulated stage, offline analysis, plotting, fitting, ROS.
FORBIDDEN = ("piezo_control.plant", "piezo_control.analysis", "piezo_control.experiments",
             "matplotlib", "scipy", "rclpy")

CHILD = r"""
import importlib, json, pkgutil, sys
import numba, numpy
before = set(sys.modules)
for target in sys.argv[1:]:
    module = importlib.import_module(target)
    for info in pkgutil.walk_packages(getattr(module, "__path__", []), target + "."):
        importlib.import_module(info.name)
print(json.dumps(sorted(set(sys.modules) - before)))
"""


def loaded_by(*targets: str) -> list[str]:
    done = subprocess.run([sys.executable, "-c", CHILD, *targets], capture_output=True, text=True,
                          cwd=ROOT, timeout=300)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def forbidden_in(modules: list[str]) -> list[str]:
    return [m for m in modules if m.startswith(FORBIDDEN)]


def test_the_controller_and_its_runtime_load_no_simulator_matplotlib_scipy_or_ros():
    modules = loaded_by("piezo_control.control", "piezo_control.safety",
                        "piezo_control.references.waveforms")
    assert "piezo_control.control.runtime" in modules
    assert "piezo_control.control.laws.adaptive" in modules
    assert forbidden_in(modules) == []


def test_no_module_of_the_control_room_names_the_simulator_matplotlib_or_scipy():
    for path in (ROOT / "piezo_control" / "control").rglob("*.py"):
        module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
        for node in ast.walk(ast.parse(path.read_text())):
            names = imported_modules(node, module)
            assert forbidden_in(names) == [], f"{path.relative_to(ROOT)}:{node.lineno}"


def test_the_name_check_resolves_relative_and_package_imports():
    module = "piezo_control.control.runtime"
    for source in ("from ..plant import stage", "from piezo_control import plant",
                   "from ..analysis.simulation import simulate", "import scipy.signal"):
        assert forbidden_in(imported_modules(ast.parse(source).body[0], module)), source
    assert not forbidden_in(imported_modules(ast.parse("from .laws import pi").body[0], module))


def test_the_check_sees_the_simulator_where_it_is_loaded():
    # the offline loop runs controller and plant together: the same check must catch the plant
    modules = loaded_by("piezo_control.analysis.simulation")
    assert "piezo_control.plant.stage" in forbidden_in(modules)
