"""The package builds with colcon as in a ROS workspace and installs what `ros2 run` needs."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent


@pytest.mark.slow
def test_colcon_build_installs_executables_and_data() -> None:
    # colcon from the test set-up: beside this interpreter (setup.py's `test` extra)
    path = os.pathsep.join((str(Path(sys.executable).parent), os.environ.get("PATH", "")))
    result = subprocess.run(["bash", str(ROOT / "tools" / "check_colcon.sh")],
                            capture_output=True, text=True, timeout=300,
                            env={**os.environ, "PATH": path})
    assert result.returncode == 0, result.stdout + result.stderr
    assert "MISSING" not in result.stdout + result.stderr
