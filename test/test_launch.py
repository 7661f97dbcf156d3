"""launch/piezo_control.launch.py: its arguments as `ros2 launch ... --show-args` shows them, and
several parameter files through ``params_file``, each over the ones before it.

Where launch and launch_ros are installed the file is loaded as `ros2 launch` loads it; without
them (the PyPI venv) its ``params_files`` and its argument descriptions are read from the
source."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parent.parent
LAUNCH_FILE = ROOT / "launch" / "piezo_control.launch.py"
SOURCE = ast.parse(LAUNCH_FILE.read_text())


def params_files(value: str) -> list[str]:
    """The launch file's own ``params_files``, run without launch installed."""
    function = next(node for node in SOURCE.body
                    if isinstance(node, ast.FunctionDef) and node.name == "params_files")
    namespace = {"yaml": yaml}
    exec(compile(ast.Module([function], []), str(LAUNCH_FILE), "exec"), namespace)
    return namespace["params_files"](value)


def declared_descriptions() -> dict[str, str]:
    """name -> description of every DeclareLaunchArgument in the source."""
    return {call.args[0].value: next(k.value.value for k in call.keywords
                                     if k.arg == "description")
            for call in ast.walk(SOURCE)
            if isinstance(call, ast.Call) and getattr(call.func, "id", "") ==
            "DeclareLaunchArgument"}


@pytest.mark.parametrize(("value", "files"), [
    ("/ws/share/piezo_control/config/px300_demo.yaml",
     ["/ws/share/piezo_control/config/px300_demo.yaml"]),
    ("gains.yaml", ["gains.yaml"]),
    ("[/a/px300_demo.yaml, /a/px300_pi_notch.yaml]",
     ["/a/px300_demo.yaml", "/a/px300_pi_notch.yaml"]),
    ("['/a b/demo.yaml']", ["/a b/demo.yaml"]),
])
def test_params_file_is_one_file_or_a_yaml_list_of_them(value, files):
    assert params_files(value) == files


def test_show_args_says_params_file_takes_a_list_over_each_other():
    descriptions = declared_descriptions()
    assert set(descriptions) == {"params_file", "namespace", "loop_cpu"}
    assert "YAML list" in descriptions["params_file"]
    assert "each over the ones before it" in descriptions["params_file"]


@pytest.fixture
def launch_description(tmp_path, monkeypatch):
    """The launch file loaded as `ros2 launch` does, the package's share in an ament prefix."""
    pytest.importorskip("launch_ros")
    from launch.launch_description_sources import get_launch_description_from_python_launch_file

    marker = tmp_path / "share" / "ament_index" / "resource_index" / "packages" / "piezo_control"
    marker.parent.mkdir(parents=True)
    marker.touch()
    (tmp_path / "share" / "piezo_control").mkdir()
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    return get_launch_description_from_python_launch_file(str(LAUNCH_FILE))


def test_launch_arguments_as_ros2_launch_shows_them(launch_description, tmp_path):
    from launch import LaunchContext
    from launch.utilities import perform_substitutions

    arguments = {a.name: a for a in launch_description.get_launch_arguments()}
    assert set(arguments) == set(declared_descriptions())
    assert "YAML list" in arguments["params_file"].description
    default = perform_substitutions(LaunchContext(), arguments["params_file"].default_value)
    assert default == str(tmp_path / "share" / "piezo_control" / "config" / "px300_demo.yaml")


def test_each_node_gets_every_params_file_in_order(launch_description, tmp_path):
    from launch import LaunchContext
    from launch.actions import OpaqueFunction

    demo, overlay = tmp_path / "demo.yaml", tmp_path / "overlay.yaml"
    for path in (demo, overlay):
        path.write_text("/**:\n  ros__parameters: {}\n")
    context = LaunchContext()
    context.launch_configurations.update(
        {"params_file": f"[{demo}, {overlay}]", "namespace": "x", "loop_cpu": ""})
    opaque = next(e for e in launch_description.entities if isinstance(e, OpaqueFunction))
    nodes = opaque.execute(context)
    assert [node.node_executable for node in nodes] == [
        "plant", "reference_generator", "controller"]
    for node in nodes:
        node._perform_substitutions(context)
        # launch_ros's --params-file arguments, in order: (path, is a file)
        assert node._Node__expanded_parameter_arguments == [(str(demo), True),
                                                            (str(overlay), True)]
