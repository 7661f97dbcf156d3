"""The packages whose ``__all__`` is imported on first use (piezo_control.lazy_exports): each name
comes from its module, importing one module loads none of its siblings, and the offline metrics
load no compiled loop, plant or controller."""

from __future__ import annotations

import importlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
# The ROS-free packages of lazy names (piezo_control.ros's need rclpy to resolve).
PACKAGES = ("piezo_control.analysis", "piezo_control.bags")


def loaded_by(target: str) -> list[str]:
    """The modules a fresh interpreter holds after importing ``target``."""
    child = (f"import json, sys; import {target}; "
             "print(json.dumps(sorted(sys.modules)))")
    done = subprocess.run([sys.executable, "-c", child], capture_output=True, text=True,
                          cwd=ROOT, timeout=120)
    assert done.returncode == 0, done.stderr
    return json.loads(done.stdout.strip().splitlines()[-1])


def test_the_metrics_load_no_numba_plant_controller_or_offline_loop():
    modules = loaded_by("piezo_control.analysis.metrics")
    assert "piezo_control.analysis.metrics" in modules
    heavy = [m for m in modules if m.split(".")[0] == "numba" or m.startswith((
        "piezo_control.plant", "piezo_control.control", "piezo_control.analysis.simulation",
        "piezo_control.numerics"))]
    assert heavy == []


def test_the_check_sees_the_offline_loop_where_it_is_loaded():
    modules = loaded_by("piezo_control.analysis.simulation")
    assert "numba" in modules and "piezo_control.plant.stage" in modules


@pytest.mark.parametrize("package", PACKAGES)
def test_each_name_of_all_is_its_modules(package):
    root = importlib.import_module(package)
    assert root.__all__ == sorted(set(root.__all__))
    assert set(root.__all__) <= set(dir(root))
    for name in root.__all__:
        value = getattr(root, name)
        modules = [m for m in list(sys.modules) if m.startswith(f"{package}.")]
        assert any(getattr(sys.modules[m], name, None) is value for m in modules), name
    with pytest.raises(AttributeError, match="no attribute 'not_a_name'"):
        root.not_a_name  # noqa: B018
