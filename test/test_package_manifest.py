"""package.xml names what the package imports, so that `rosdep install` brings all of it: every
ROS package the code and the launch file import, and every install_requires of setup.py by its
rosdep key."""

from __future__ import annotations

import ast
import sys
import xml.etree.ElementTree as ElementTree
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
# Python module -> its rosdep key. mcap has no key of its own: mcap-ros2-support requires it.
ROSDEP_KEYS = {"numpy": "python3-numpy", "numba": "python3-numba", "yaml": "python3-yaml",
               "mcap": "mcap-ros2-support", "rosbags": "python3-rosbags-pip",
               "matplotlib": "python3-matplotlib", "scipy": "python3-scipy"}
MODULE_OF_DISTRIBUTION = {"PyYAML": "yaml"}  # where pip's name is not the module's


def exec_depends() -> set[str]:
    root = ElementTree.parse(ROOT / "package.xml").getroot()
    return {element.text.strip() for element in root.iter("exec_depend")}


def install_requires() -> list[str]:
    call = next(node for node in ast.walk(ast.parse((ROOT / "setup.py").read_text()))
                if isinstance(node, ast.Call) and getattr(node.func, "id", None) == "setup")
    keyword = next(k for k in call.keywords if k.arg == "install_requires")
    return ast.literal_eval(keyword.value)


def imported(path: Path) -> set[str]:
    """The top-level modules ``path`` imports, less the standard library and the package."""
    names = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0:
            names.add(node.module)
    return {name.split(".")[0] for name in names} - set(sys.stdlib_module_names) - {
        "piezo_control"}


def undeclared(modules: set[str]) -> set[str]:
    """The modules package.xml names neither as a ROS package nor by their rosdep key."""
    declared = exec_depends()
    return {module for module in modules if ROSDEP_KEYS.get(module, module) not in declared}


def test_every_import_of_the_launch_file_is_an_exec_depend():
    modules = imported(ROOT / "launch" / "piezo_control.launch.py")
    assert {"launch", "launch_ros", "ament_index_python"} <= modules
    assert undeclared(modules) == set()


def test_every_import_of_the_package_is_an_exec_depend():
    modules = set().union(*map(imported, (ROOT / "piezo_control").rglob("*.py")))
    assert {"rclpy", "rcl_interfaces", "numpy", "mcap"} <= modules
    assert undeclared(modules) == set()


def test_every_install_requires_is_an_exec_depend_by_its_rosdep_key():
    modules = {MODULE_OF_DISTRIBUTION.get(name, name) for name in install_requires()}
    assert modules <= set(ROSDEP_KEYS), "a new requirement: its rosdep key here and in package.xml"
    assert undeclared(modules) == set()
    assert "mcap-ros2-support" in exec_depends()  # rosdep's way to mcap
