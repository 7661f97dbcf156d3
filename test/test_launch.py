"""launch/piezo_control.launch.py: its arguments as `ros2 launch ... --show-args` shows them, and
several parameter files through ``params_file``, each over the ones before it.

Where launch and launch_ros are installed the file is loaded as `ros2 launch` loads it; without
them (the PyPI venv) its ``params_files`` and its argument descriptions are read from the
source."""

from __future__ import annotations

import ast
import importlib.util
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
    assert set(descriptions) == {"params_file", "namespace", "loop_cpu", "managed", "autostart"}
    assert "YAML list" in descriptions["params_file"]
    assert "each over the ones before it" in descriptions["params_file"]


class Recorded:
    """A launch action or event as the launch file made it: its class's name and arguments."""

    def __init__(self, kind: str, *args: object, **kwargs: object) -> None:
        self.kind, self.args, self.kwargs = kind, args, kwargs


def axis_actions(**arguments: str) -> list[Recorded]:
    """The launch file's ``axis_nodes`` run on launch arguments, launch's classes recorded."""
    names = {"is_true", "axis_nodes", "autostarted"}
    functions = [node for node in SOURCE.body
                 if isinstance(node, ast.FunctionDef) and node.name in names]
    constants = [node for node in SOURCE.body if isinstance(node, ast.Assign)]

    class Configuration:
        def __init__(self, name: str, default: str | None = None) -> None:
            self.name, self.default = name, default

        def perform(self, context: dict[str, str]) -> str:
            return context.get(self.name, self.default)

    namespace: dict[str, object] = {
        "LaunchConfiguration": Configuration, "params_files": params_files,
        "Transition": type("Transition", (), {"TRANSITION_CONFIGURE": 1,
                                              "TRANSITION_ACTIVATE": 3}),
        "matches_action": lambda action: ("matches", action),
        **{kind: (lambda kind: lambda *a, **k: Recorded(kind, *a, **k))(kind) for kind in (
            "Node", "LifecycleNode", "EmitEvent", "ChangeState", "RegisterEventHandler",
            "OnStateTransition")}}
    exec(compile(ast.Module([*constants, *functions], []), str(LAUNCH_FILE), "exec"), namespace)
    return namespace["axis_nodes"]({"params_file": "demo.yaml", **arguments})


def test_by_default_the_launch_starts_the_unmanaged_nodes():
    actions = axis_actions()
    assert [(a.kind, a.kwargs["executable"]) for a in actions] == [
        ("Node", "plant"), ("Node", "reference_generator"), ("Node", "controller")]


def test_managed_nodes_are_configured_then_activated_once_configured_only():
    actions = axis_actions(managed="true")
    nodes = [a for a in actions if a.kind in ("Node", "LifecycleNode")]
    assert [(a.kind, a.kwargs["executable"], a.kwargs["name"]) for a in nodes] == [
        ("LifecycleNode", "plant_managed", "plant"), ("Node", "reference_generator",
                                                      "reference_generator"),
        ("LifecycleNode", "controller_managed", "controller")]
    for node in (nodes[0], nodes[2]):
        handler = next(a.args[0] for a in actions if a.kind == "RegisterEventHandler"
                       and a.args[0].kwargs["target_lifecycle_node"] is node)
        # activate on configuring -> inactive only: a deactivate (active -> inactive) stays
        assert (handler.kwargs["start_state"], handler.kwargs["goal_state"]) == (
            "configuring", "inactive")
        [activate] = handler.kwargs["entities"]
        configure = next(a for a in actions if a.kind == "EmitEvent"
                         and a.kwargs["event"].kwargs["lifecycle_node_matcher"][1] is node)
        assert activate.kwargs["event"].kwargs["transition_id"] == 3  # activate
        assert configure.kwargs["event"].kwargs["transition_id"] == 1  # configure
    assert [a.kind for a in axis_actions(managed="true", autostart="false")] == [
        "LifecycleNode", "Node", "LifecycleNode"]
    with pytest.raises(ValueError, match="managed"):
        axis_actions(managed="yes")


# launch_ros is not on the package registry (PyPI's `launch` is another project): the PyPI venv
# reads the file's source instead (above); ../shared/tools/ros2cli-venv.sh builds it from source.
WITHOUT_LAUNCH_ROS = pytest.mark.skipif(
    importlib.util.find_spec("launch_ros") is None,
    reason="launch_ros not installed (not on PyPI): the file loaded as `ros2 launch` loads it"
           " only on a Jazzy install; its source is tested above")


@pytest.fixture
def launch_description(tmp_path, monkeypatch):
    """The launch file loaded as `ros2 launch` does, the package's share in an ament prefix."""
    from launch.launch_description_sources import get_launch_description_from_python_launch_file

    marker = tmp_path / "share" / "ament_index" / "resource_index" / "packages" / "piezo_control"
    marker.parent.mkdir(parents=True)
    marker.touch()
    (tmp_path / "share" / "piezo_control").mkdir()
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(tmp_path))
    return get_launch_description_from_python_launch_file(str(LAUNCH_FILE))


@WITHOUT_LAUNCH_ROS
def test_launch_arguments_as_ros2_launch_shows_them(launch_description, tmp_path):
    from launch import LaunchContext
    from launch.utilities import perform_substitutions

    arguments = {a.name: a for a in launch_description.get_launch_arguments()}
    assert set(arguments) == set(declared_descriptions())
    assert "YAML list" in arguments["params_file"].description
    default = perform_substitutions(LaunchContext(), arguments["params_file"].default_value)
    assert default == str(tmp_path / "share" / "piezo_control" / "config" / "px300_demo.yaml")


@WITHOUT_LAUNCH_ROS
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
