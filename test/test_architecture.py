"""The arrows of the README's Architecture section: a room imports only rooms on lines below
its own, read from every module's syntax tree (a function-level import counts too)."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "piezo_control"
# The README's diagram, top line first; rooms on one line import nothing of each other.
LINES = (("cli",), ("ros",), ("tuning",), ("experiments",), ("bags",), ("analysis",),
         ("plant", "control"), ("references",), ("safety",), ("params", "numerics"))
LEVEL = {room: len(LINES) - i for i, line in enumerate(LINES) for room in line}
HELPERS = {"lazy_exports", "dependencies"}  # modules beside the rooms, free to import
GATHERS = {"params/tables.py"}  # each node's table, gathered from the rooms above


def imported_rooms(path: Path) -> set[str]:
    rooms = set()
    for node in ast.walk(ast.parse(path.read_text())):
        names = ([node.module] if isinstance(node, ast.ImportFrom) and node.level == 0
                 and node.module else [a.name for a in node.names]
                 if isinstance(node, ast.Import) else [])
        rooms |= {name.split(".")[1] for name in names
                  if name.startswith("piezo_control.") and name.count(".") >= 1}
    return rooms - HELPERS


def test_every_room_is_on_the_diagram() -> None:
    rooms = {p.name for p in PACKAGE.iterdir() if (p / "__init__.py").exists()}
    assert rooms == set(LEVEL)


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
