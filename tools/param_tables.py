"""Print the README's parameter tables from the nodes' ParamSpec tables (one source of truth).

Run: python tools/param_tables.py; test/test_docs.py checks README.md holds its output.
"""

from __future__ import annotations

from collections.abc import Mapping

from piezo_control.core.parameters import CONTROLLER_PARAMS, ParamSpec
from piezo_control.ros.nodes.plant import PLANT_PARAMS
from piezo_control.ros.nodes.recorder import RECORDER_PARAMS
from piezo_control.ros.nodes.reference_generator import REFERENCE_PARAMS


def table(title: str, specs: Mapping[str, ParamSpec]) -> str:
    rows = [f"#### {title}", "", "| parameter | type | default | unit | range | live | meaning |",
            "|---|---|---|---|---|---|---|"]
    for spec in specs.values():
        if spec.choices:
            span = " / ".join(spec.choices)
        elif spec.low is None and spec.high is None:
            span = ""
        else:
            span = f"[{spec.low:g}, {spec.high:g}]"
        rows.append(f"| `{spec.name}` | {spec.kind.__name__} | `{spec.default}` | {spec.unit} |"
                    f" {span} | {'no' if spec.read_only else 'yes'} | {spec.description} |")
    return "\n".join(rows)


def tables() -> str:
    return "\n\n".join([table("plant", PLANT_PARAMS),
                        table("reference_generator", REFERENCE_PARAMS),
                        table("controller", CONTROLLER_PARAMS),
                        table("recorder", RECORDER_PARAMS)])


if __name__ == "__main__":
    print(tables())
