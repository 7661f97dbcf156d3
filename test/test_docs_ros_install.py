"""README's commands for a ROS 2 Jazzy install, against the code and the upstream tools: one
controller, the launch file's own arguments, the flags a 1 kHz topic needs, rosdep for every
dependency, and where `ros2 node info` users find the parameter services."""

from __future__ import annotations

import re
import time
from pathlib import Path

from test_launch import declared_descriptions

ROOT = Path(__file__).resolve().parent.parent
README = (ROOT / "README.md").read_text()
USAGE = (ROOT / "docs" / "usage.md").read_text()
NODES = ("plant", "reference_generator", "controller")  # what the launch file starts


def jazzy_commands() -> list[str]:
    section = README.split("## On a ROS 2 Jazzy install", 1)[1].split("\n## ", 1)[0]
    return [line for block in re.findall(r"```bash\n(.*?)```", section, flags=re.S)
            for line in block.splitlines()]


def test_nothing_the_launch_starts_is_run_again_beside_it():
    commands = jazzy_commands()
    launched = next(i for i, line in enumerate(commands) if line.startswith("ros2 launch"))
    again = [line for line in commands[launched + 1:]
             if re.match(rf"ros2 run piezo_control ({'|'.join(NODES)})\b", line)]
    assert again == [], "a second node of the same name beside the launch's"


def test_the_launch_arguments_named_are_the_launch_files():
    named = set(re.findall(r"`(\w+):=", README.split("## On a ROS 2 Jazzy install", 1)[1]
                           .split("\n## ", 1)[0]))
    assert named == set(declared_descriptions())
    assert 'params_file:="[' in USAGE  # the list, with an overlay


def test_a_1khz_echo_is_shown_without_lost_message_reports_and_rosdep_brings_mcap():
    assert any("ros2 topic echo" in line and "--no-lost-messages" in line
               for line in jazzy_commands())
    assert "rosdep install --from-paths src --ignore-src -y" in "\n".join(jazzy_commands())
    for text in (README, USAGE):
        assert "pip install mcap" not in text


def test_the_docs_say_where_ros2_node_info_users_find_the_parameter_services():
    assert "ros2 node list -a" in README and "ros2 node list -a" in USAGE
    assert "`_<node>_parameter_services`" in USAGE and "ros2 service list" in USAGE


def test_parameter_services_are_on_the_hidden_node_the_docs_name(ros_env):
    """What `ros2 node info /plant` and `ros2 node info --include-hidden
    /_plant_parameter_services` list, read from the graph as ros2cli reads it."""
    import rclpy
    from rclpy.node import Node

    from piezo_control.ros.executor import PiezoNode

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        plant = PiezoNode("plant", context=context)
        observer = Node("docs_observer", context=context)
        hidden = "_plant_parameter_services"

        def services(node: str) -> set[str]:
            return {name for name, _ in observer.get_service_names_and_types_by_node(node, "/")}

        deadline = time.monotonic() + 10.0
        while "/plant/get_parameters" not in services(hidden) and time.monotonic() < deadline:
            time.sleep(0.1)
        assert (hidden, "/") in observer.get_node_names_and_namespaces()
        assert {"/plant/get_parameters", "/plant/set_parameters"} <= services(hidden)
        assert not any("parameter" in name for name in services("plant"))
        plant.destroy_node()
        observer.destroy_node()
    finally:
        rclpy.shutdown(context=context)
