"""The arrows of the README's Architecture section: a room imports only rooms on lines below
its own, read from the README's diagram and from every module's syntax tree (a function-level
import and a relative one count too)."""

from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "piezo_control"
GATHERS = {"params/tables.py"}  # each node's table, gathered from the rooms above


def diagram_lines() -> list[list[str]]:
    """The rooms of each line of the README's diagram (``### The arrows``), top line first;
    rooms on one line import nothing of each other."""
    block = (ROOT / "README.md").read_text().split("### The arrows", 1)[1].split("```", 2)[1]
    return [re.findall(r"(\w+)/", leading.group(0)) for line in block.splitlines()
            if (leading := re.match(r"(?:\w+/\s+)+", line))]


LINES = diagram_lines()
LEVEL = {room: len(LINES) - i for i, line in enumerate(LINES) for room in line}


def imported_modules(node: ast.AST, module: str) -> list[str]:
    """The dotted names an import statement of ``module`` (dotted) loads, relative ones
    resolved; ``from piezo_control import x`` names piezo_control.x."""
    if isinstance(node, ast.Import):
        return [alias.name for alias in node.names]
    if not isinstance(node, ast.ImportFrom):
        return []
    base = node.module or ""
    if node.level:
        parent = module.split(".")[:-node.level]
        base = ".".join([*parent, base] if base else parent)
    return [base, *(f"{base}.{alias.name}" for alias in node.names)]


def imported_rooms(path: Path) -> set[str]:
    """The rooms a module imports (a package's __init__ is the module "<package>.__init__", so
    that its relative imports resolve from the package)."""
    module = ".".join(path.relative_to(ROOT).with_suffix("").parts)
    names = [name for node in ast.walk(ast.parse(path.read_text()))
             for name in imported_modules(node, module)]
    return {name.split(".")[1] for name in names if name.startswith("piezo_control.")} & set(LEVEL)


def test_the_diagram_names_every_room_once() -> None:
    rooms = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    named = [room for line in LINES for room in line]
    assert sorted(named) == sorted(rooms)


def test_a_room_imports_only_rooms_below_it() -> None:
    wrong = []
    for path in sorted(PACKAGE.rglob("*.py")):
        relative = path.relative_to(PACKAGE)
        if len(relative.parts) < 2 or relative.as_posix() in GATHERS:
            continue
        room = relative.parts[0]
        wrong += [f"{relative.as_posix()} imports {other}" for other in imported_rooms(path)
                  if other != room and LEVEL[other] >= LEVEL[room]]
    assert wrong == []


def test_the_check_sees_relative_and_package_imports() -> None:
    cases = {"from ..plant import stage": "piezo_control.plant",
             "from piezo_control import plant": "piezo_control.plant",
             "from .laws import pi": "piezo_control.control.laws",
             "import piezo_control.plant.stage": "piezo_control.plant.stage"}
    for source, name in cases.items():
        node = ast.parse(source).body[0]
        assert name in imported_modules(node, "piezo_control.control.runtime"), source
    assert imported_modules(ast.parse("from . import laws").body[0],
                            "piezo_control.control.__init__") == [
        "piezo_control.control", "piezo_control.control.laws"]
