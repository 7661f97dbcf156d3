"""The package's parameter files (config/*.yaml), found without ROS: from the source tree, an
installed share/piezo_control/, or the ament index when there is one."""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

PACKAGE = "piezo_control"


def config_file(name: str) -> Path:
    """A file of config/, from the source tree or from an installed share/piezo_control/."""
    candidates = [Path(__file__).resolve().parents[2] / "config" / name,
                  Path(sys.prefix) / "share" / PACKAGE / "config" / name]
    try:
        from ament_index_python.packages import get_package_share_directory

        candidates.append(Path(get_package_share_directory(PACKAGE)) / "config" / name)
    except (ImportError, LookupError, OSError):
        pass  # no ament index (AMENT_PREFIX_PATH unset): a pip install without ROS
    for path in candidates:
        if path.is_file():
            return path
    raise FileNotFoundError(f"config file {name!r} not found in {[str(c) for c in candidates]}")


def config_parameters(name: str, node: str) -> dict[str, Any]:
    """The parameters config file ``name`` gives node ``node`` (its ``/**/NODE`` section)."""
    import yaml

    return dict(yaml.safe_load(config_file(name).read_text())[f"/**/{node}"]["ros__parameters"])
