"""The compiled core's disk cache is keyed by its sources (piezo_control.numerics.jit.cache_dir):
numba checks a cached function against its own file only, so an edit of a callee in another module
would otherwise leave its callers running the old machine code."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SHOW = ("import numba, piezo_control.numerics.jit as j; print(j.cache_dir());"
        " print(numba.config.CACHE_DIR)")


def cache_place(tree: Path, home: Path) -> list[str]:
    env = {k: v for k, v in os.environ.items() if k != "NUMBA_CACHE_DIR"}
    env.update(PYTHONPATH=str(tree), XDG_CACHE_HOME=str(home))
    done = subprocess.run([sys.executable, "-c", SHOW], env=env, cwd=tree, capture_output=True,
                          text=True, timeout=120, check=True)
    return done.stdout.split()


def test_an_edit_of_any_core_module_moves_the_cache(tmp_path: Path) -> None:
    tree = tmp_path / "tree"
    shutil.copytree(ROOT / "piezo_control", tree / "piezo_control",
                    ignore=shutil.ignore_patterns("__pycache__"))
    first = cache_place(tree, tmp_path / "cache")
    assert first[0] == first[1]  # numba uses it
    assert Path(first[0]).is_relative_to(tmp_path / "cache" / "piezo_control")
    assert cache_place(tree, tmp_path / "cache") == first  # stable while nothing changes
    callee = tree / "piezo_control" / "plant" / "signal_chain.py"  # a callee of stage.py
    with open(callee, "a") as source:
        source.write("# edited\n")
    assert cache_place(tree, tmp_path / "cache")[0] != first[0]


def test_other_versions_caches_go_once_a_month_old(tmp_path: Path) -> None:
    tree = tmp_path / "tree"
    shutil.copytree(ROOT / "piezo_control", tree / "piezo_control",
                    ignore=shutil.ignore_patterns("__pycache__"))
    versions = tmp_path / "cache" / "piezo_control"
    old, recent = versions / "numba-0000000000000000", versions / "numba-1111111111111111"
    for other in (old, recent):
        (other / "plant").mkdir(parents=True)
    month = time.time() - 31 * 86400
    os.utime(old, (month, month))
    current = Path(cache_place(tree, tmp_path / "cache")[0])
    assert current.is_dir() and recent.is_dir() and not old.exists()
