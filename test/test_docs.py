"""docs/interface.md documents every parameter exactly as the nodes declare it, and every topic."""

import runpy
from pathlib import Path

from piezo_control.params import interface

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


def test_interface_doc_names_every_controller_state_field():
    row = next(line for line in INTERFACE.read_text().splitlines()
               if line.startswith(f"| `{interface.CONTROLLER_STATE}` |"))
    missing = [name for name in interface.STATE_FIELDS if f"`{name}`" not in row]
    assert not missing, f"docs/interface.md's controller_state row lacks {missing}"


def test_readme_writes_nan_as_yaml_does():
    """`ros2 param set` and `-p NAME:=VALUE` read YAML: NaN is .nan, a bare nan a string."""
    import re

    text = (ROOT / "README.md").read_text()
    bare = re.findall(r"(?:param set \S+ \S+|:=)\s*([+-]?(?:nan|inf))\b", text, re.IGNORECASE)
    assert not bare, f"README.md writes {bare}: .nan / .inf in YAML"
    assert "ros2 run piezo_control piezo" in text  # how `piezo` runs on a ROS install
