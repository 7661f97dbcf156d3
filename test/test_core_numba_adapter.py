"""What piezo_control.numerics.numba_adapter takes from numba beyond its public API, checked against
the installed numba; and what it is for: copies of the same sources at two paths (a colcon
install, a clone) share the compiled code, while an edit of a source still starts a fresh cache."""

from __future__ import annotations

import inspect
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numba
import pytest
from numba.core import caching

from piezo_control.numerics import numba_adapter
from piezo_control.numerics.numba_adapter import SourcesKeyedLocator

ROOT = Path(__file__).resolve().parent.parent

# A small compile: hand-written functions of two rooms and a generated one (numerics/codegen.py).
CHILD = """
from piezo_control.numerics.bounds import clamp
from piezo_control.control.laws.adaptive import AdaptiveGains, limited, smoothed_sign
four = (1.0,) * 4
gains = AdaptiveGains(1.0, 1.0, 1.0, False, -1.0, 1.0, 0.0, 1.0, 0.1, 10.0, four, 0.0, four,
                      four, True)
print(clamp(2.0, 0.0, 1.0), smoothed_sign(0.5, 1.0), limited(gains, -2.0, 2.0).voltage_max)
"""
RESULT = "1.0 0.5 2.0"


def copy_of_the_package(at: Path) -> Path:
    shutil.copytree(ROOT / "piezo_control", at / "piezo_control",
                    ignore=shutil.ignore_patterns("__pycache__"))
    return at


def compile_in(tree: Path, home: Path) -> str:
    """The child's NUMBA_DEBUG_CACHE log, run from ``tree`` with ``home`` as XDG_CACHE_HOME."""
    env = {k: v for k, v in os.environ.items()
           if k not in ("NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES", "NUMBA_DISABLE_JIT")}
    env.update(PYTHONPATH=str(tree), XDG_CACHE_HOME=str(home), NUMBA_DEBUG_CACHE="1")
    done = subprocess.run([sys.executable, "-c", CHILD], env=env, cwd=tree, capture_output=True,
                          text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.splitlines()[-1] == RESULT, done.stdout
    return done.stdout


def cache_files(home: Path) -> dict[str, int]:
    return {str(path.relative_to(home)): path.stat().st_mtime_ns
            for path in home.rglob("*") if path.suffix in (".nbi", ".nbc")}


def test_a_copy_at_another_path_loads_the_first_copys_machine_code(tmp_path: Path) -> None:
    first, second = copy_of_the_package(tmp_path / "a"), copy_of_the_package(tmp_path / "b")
    home = tmp_path / "cache"
    log = compile_in(first, home)
    assert "[cache] data saved" in log
    filled = cache_files(home)
    assert any("piezo_control_generated_replace" in name for name in filled)  # codegen's too
    assert not any(re.search(r"_[0-9a-f]{40}", name) for name in filled)  # no path hash
    log = compile_in(second, home)
    assert "saved" not in log, log  # nothing compiled again
    assert log.count("[cache] data loaded") >= 3
    assert cache_files(home) == filled
    with open(second / "piezo_control" / "numerics" / "bounds.py", "a") as source:
        source.write("# edited\n")
    assert "[cache] data saved" in compile_in(second, home)  # an edit: a fresh cache


def test_the_locator_has_all_numba_asks_of_one(tmp_path: Path,
                                               monkeypatch: pytest.MonkeyPatch) -> None:
    abstract = caching._CacheLocator.__abstractmethods__  # what numba's locators must have
    asked = set(re.findall(r"(?<!\w)_?locator\.(\w+)", inspect.getsource(caching)))  # it reads
    assert {"get_cache_path", "get_source_stamp", "_py_file"} <= asked, (
        "numba.core.caching reads other things of a locator now: check numba_adapter")
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path))
    from piezo_control.numerics import bounds
    clamp = getattr(bounds.clamp, "py_func", bounds.clamp)  # the Python function numba decorated
    locator = SourcesKeyedLocator.from_function(clamp, bounds.__file__)
    assert locator is not None
    missing = sorted(name for name in abstract | asked if not hasattr(locator, name))
    assert missing == [], f"numba's cache asks a locator for {missing}: add them to numba_adapter"
    signature = inspect.signature(caching._CacheLocator.from_function)
    assert list(signature.parameters) == ["py_func", "py_file"], (
        "numba calls a locator's from_function otherwise now: check numba_adapter")
    assert Path(locator.get_cache_path()) == tmp_path / "piezo_control.numerics.bounds"
    copy = tmp_path / "copy.py"
    shutil.copy(bounds.__file__, copy)
    os.utime(copy, (0, 0))
    assert locator.get_source_stamp() == SourcesKeyedLocator(clamp, str(copy)).get_source_stamp()


def test_numba_takes_locator_classes_by_dotted_path_and_its_own_by_name() -> None:
    assert hasattr(numba.config, "CACHE_LOCATOR_CLASSES"), (
        "numba has no CACHE_LOCATOR_CLASSES any more: numba_adapter.install does nothing")
    value = numba_adapter.locator_classes()
    assert value is not None, "numba.core.caching.CacheImpl._locator_classes is gone"
    own, *defaults = value.split(",")
    assert own == "piezo_control.numerics.numba_adapter.SourcesKeyedLocator"
    assert "UserProvidedCacheLocator" in defaults  # numba's own follow for other packages
    assert all(getattr(caching, name) in caching.CacheImpl._locator_classes for name in defaults)
    reader = inspect.getsource(caching.CacheImpl.__init__)
    assert "config.CACHE_LOCATOR_CLASSES" in reader and "import_module" in reader, (
        "numba reads its locator classes otherwise now: check numba_adapter.install")


def test_numba_files_a_compiled_function_of_the_package_by_its_module() -> None:
    if numba.config.DISABLE_JIT or {"NUMBA_CACHE_DIR", "NUMBA_CACHE_LOCATOR_CLASSES"} & set(
            os.environ):
        pytest.skip("plain Python, or the user's own cache: numba's locators")
    from piezo_control.numerics.bounds import clamp
    locator = clamp._cache._impl.locator
    assert isinstance(locator, SourcesKeyedLocator)
    assert Path(locator.get_cache_path()) == (Path(numba.config.CACHE_DIR)
                                              / "piezo_control.numerics.bounds")


def test_a_function_of_another_package_keeps_numbas_locator(
        tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(numba.config, "CACHE_DIR", str(tmp_path / "cache"))
    source = tmp_path / "elsewhere.py"
    source.write_text("def f():\n    return 1\n")
    namespace: dict[str, object] = {"__name__": "elsewhere"}
    exec(compile(source.read_text(), str(source), "exec"), namespace)
    assert SourcesKeyedLocator.from_function(namespace["f"], str(source)) is None
