"""docs/interface.md documents every parameter exactly as the nodes declare it, and every topic."""

import runpy
from pathlib import Path

from piezo_control.core import interface

ROOT = Path(__file__).resolve().parent.parent
INTERFACE = ROOT / "docs" / "interface.md"


def test_interface_doc_holds_the_generated_parameter_tables():
    tool = runpy.run_path(str(ROOT / "tools" / "param_tables.py"))
    _, generated, _ = tool["split"](INTERFACE.read_text())
    assert generated == tool["tables"](), (
        "docs/interface.md's parameter tables are stale: run python tools/param_tables.py --write")


def test_interface_doc_names_every_loop_topic_with_its_type():
    text = INTERFACE.read_text()
    for topic, kind in interface.TOPIC_TYPES.items():
        assert f"| `{topic}` | `{kind}` |" in text, topic
    for topic in (interface.CLOCK, interface.DIAGNOSTICS):
        assert f"`{topic}`" in text, topic
