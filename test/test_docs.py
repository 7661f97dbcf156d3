"""The README documents every parameter exactly as the nodes declare it."""

import runpy
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent


def test_readme_holds_the_generated_parameter_tables():
    tables = runpy.run_path(str(ROOT / "tools" / "param_tables.py"))["tables"]()
    assert tables in (ROOT / "README.md").read_text(), (
        "README.md's parameter tables are stale: paste the output of tools/param_tables.py")
