"""What a command needs beyond the standard library, checked before it does any work.

setup.py's install_requires and package.xml declare these, but a colcon build installs no
Python package: a command checks its imports first, so that a missing one ends it at once with
one line saying how to install it, not minutes later.
"""

from __future__ import annotations

import importlib
import sys

# module -> how to install it (pip name; rosdep key where rosdistro has one).
INSTALL = {
    "numpy": "pip install numpy (rosdep key python3-numpy)",
    "numba": "pip install numba (rosdep key python3-numba)",
    "yaml": "pip install PyYAML (rosdep key python3-yaml)",
    "mcap": "pip install mcap (rosdep key mcap-ros2-support, which requires it)",
    "rosbags": "pip install rosbags (rosdep key python3-rosbags-pip)",
    "matplotlib": "pip install matplotlib (rosdep key python3-matplotlib)",
    "scipy": "pip install scipy (rosdep key python3-scipy)",
    "rclpy": "source /opt/ros/jazzy/setup.bash, or pip install -r requirements-ros.txt",
}
BAGS = ("numpy", "yaml", "mcap", "rosbags")  # reading and writing bags (piezo_control.bags)


def missing(modules: tuple[str, ...]) -> list[str]:
    """The modules that cannot be imported."""
    result = []
    for module in modules:
        try:
            importlib.import_module(module)
        except ImportError:
            result.append(module)
    return result


def require(*modules: str, for_: str) -> None:
    """Exit with code 2 and one line on stderr if any of ``modules`` cannot be imported."""
    absent = missing(modules)
    if absent:
        how = "; ".join(INSTALL.get(module, f"pip install {module}") for module in absent)
        verb = "is" if len(absent) == 1 else "are"
        print(f"error: {for_} needs {', '.join(absent)}, which {verb} not installed: {how}",
              file=sys.stderr)
        raise SystemExit(2)
